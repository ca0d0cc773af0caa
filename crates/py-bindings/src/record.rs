//! The per-cycle record's field table from Python: `irb6.sim.live_state_fields()` lists the
//! fields of the iceoryx2 state payload in layout order (`firmware::StateRecord::FIELDS`, then
//! `sim::live::LIVE_FIELDS`), so a Python mirror of the payload can be checked against it.

use firmware::{Elem, FieldInfo, StateRecord};
use pyo3::prelude::*;

/// One field: `(name, element type "f64" | "u64" | "u32", element count, description)`.
type Field = (&'static str, &'static str, usize, &'static str);

fn field(f: &FieldInfo) -> Field {
    let elem = match f.elem {
        Elem::F64 => "f64",
        Elem::U64 => "u64",
        Elem::U32 => "u32",
    };
    (f.name, elem, f.len, f.description)
}

/// The fields of the live state payload `Irb6StateRecordV1`, in layout order (`#[repr(C)]`, no
/// padding): `(name, "f64" | "u64" | "u32", count, description)`.
#[pyfunction]
fn _live_state_fields() -> Vec<Field> {
    StateRecord::FIELDS
        .iter()
        .chain(sim::live::LIVE_FIELDS)
        .map(field)
        .collect()
}

/// Registers the field-table function.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_live_state_fields, m)?)?;
    Ok(())
}
