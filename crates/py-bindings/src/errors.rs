//! The Python exception classes (one per error family) and the mapping of the Rust errors.
//!
//! ```text
//! ValueError
//! ├── InputError                 wrong shape / dtype / NaN or inf in an input array
//! ├── KinematicsError            any refusal of the kinematics crate
//! │   ├── DescriptionError       invalid robot description or velocity configuration
//! │   ├── UnreachableError       pose outside the workspace / not achievable / no branch in limits
//! │   ├── JointLimitError        joint angle outside its range
//! │   ├── LinkageError           screw linkage out of reach or at its dead point
//! │   └── SingularityError       zero LU pivot or numerical overflow
//! ├── ForceControlError          any refusal of the force-control crate
//! │   ├── ForceControlConfigError  invalid controller / filter configuration
//! │   └── ForceControlFault        a rejected set-point (non-finite)
//! └── SimError                   any failure of the simulator crate
//!     ├── ScenarioError          unknown / unreadable / invalid scenario or field change
//!     └── IdentificationError    an ARX identification refused (orders, data, conditioning)
//! ```

use kinematics::{DescriptionError as KinDescError, KinematicsError as KinError};
use mrac::{ConfigError, Fault};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::par::RowError;

pyo3::create_exception!(
    irb6,
    InputError,
    PyValueError,
    "An input array has the wrong shape or dtype, or contains NaN/inf (the message names the \
     argument, the row of a batch and the element)."
);
pyo3::create_exception!(
    irb6,
    KinematicsError,
    PyValueError,
    "Base class of every kinematics refusal (the message is the Rust error's, with units)."
);
pyo3::create_exception!(
    irb6,
    DescriptionError,
    KinematicsError,
    "An invalid robot description or velocity configuration (the message names the field)."
);
pyo3::create_exception!(
    irb6,
    UnreachableError,
    KinematicsError,
    "The pose is outside the workspace, its orientation is not achievable by the 5-DOF arm, \
     joint 1 is undetermined (tool point on the base axis), the target is not a rotation, or \
     no IK branch lies within the joint ranges."
);
pyo3::create_exception!(
    irb6,
    JointLimitError,
    KinematicsError,
    "A joint angle lies outside the description's joint range."
);
pyo3::create_exception!(
    irb6,
    LinkageError,
    KinematicsError,
    "A screw linkage (joints 2/3) is out of reach or at its dead point, or a 1-DOF \
     displacement is beyond the forearm's reach."
);
pyo3::create_exception!(
    irb6,
    SingularityError,
    KinematicsError,
    "A vanishing LU pivot or a numerical overflow on finite (absurdly large) inputs."
);
pyo3::create_exception!(
    irb6,
    ForceControlError,
    PyValueError,
    "Base class of every force-control refusal."
);
pyo3::create_exception!(
    irb6,
    ForceControlConfigError,
    ForceControlError,
    "An invalid force-controller or filter configuration (the message names the parameter \
     and its unit)."
);
pyo3::create_exception!(
    irb6,
    ForceControlFault,
    ForceControlError,
    "A set-point was rejected (not finite); the controller kept the old value and latched the \
     fault."
);

pyo3::create_exception!(
    irb6,
    SimError,
    PyValueError,
    "Base class of every simulator failure (the message is the Rust error's)."
);
pyo3::create_exception!(
    irb6,
    ScenarioError,
    SimError,
    "An unknown, unreadable or invalid scenario, or a rejected field change (the message names \
     the file, line, field, value and unit)."
);

pyo3::create_exception!(
    irb6,
    IdentificationError,
    SimError,
    "An ARX identification was refused: invalid orders, too short a record, a zero regressor \
     column, an ill-conditioned least-squares problem or a bad validation fraction (the \
     message says which, with the values)."
);

/// The Python exception of a kinematics error, with `prefix` (e.g. `"row 3: "`) before the
/// Rust message.
pub fn kin_err(e: KinError, prefix: &str) -> PyErr {
    let msg = format!("{prefix}{e}");
    match e {
        KinError::NonFinite { .. } => InputError::new_err(msg),
        KinError::OutOfWorkspace { .. }
        | KinError::OrientationNotAchievable { .. }
        | KinError::OnBaseAxis { .. }
        | KinError::NotARotation { .. }
        | KinError::NoSolutionWithinLimits => UnreachableError::new_err(msg),
        KinError::JointLimit { .. } => JointLimitError::new_err(msg),
        KinError::ScrewOutOfReach { .. }
        | KinError::LinkageDeadPoint { .. }
        | KinError::OutOfStroke { .. } => LinkageError::new_err(msg),
        KinError::ZeroPivot { .. } | KinError::NumericalFailure => SingularityError::new_err(msg),
    }
}

/// A batch error: the row is named when the call was batched.
pub fn kin_row_err(e: RowError<KinError>, batched: bool) -> PyErr {
    if batched {
        kin_err(e.error, &format!("row {}: ", e.row))
    } else {
        kin_err(e.error, "")
    }
}

/// The Python exception of an invalid description.
pub fn desc_err(e: KinDescError) -> PyErr {
    DescriptionError::new_err(e.to_string())
}

/// The Python exception of an invalid force-control configuration.
pub fn config_err(e: ConfigError) -> PyErr {
    ForceControlConfigError::new_err(e.to_string())
}

/// The Python exception of a rejected set-point.
pub fn fault_err(e: Fault) -> PyErr {
    ForceControlFault::new_err(e.to_string())
}

/// Registers the exception classes in the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("KinematicsError", py.get_type::<KinematicsError>())?;
    m.add("DescriptionError", py.get_type::<DescriptionError>())?;
    m.add("UnreachableError", py.get_type::<UnreachableError>())?;
    m.add("JointLimitError", py.get_type::<JointLimitError>())?;
    m.add("LinkageError", py.get_type::<LinkageError>())?;
    m.add("SingularityError", py.get_type::<SingularityError>())?;
    m.add("ForceControlError", py.get_type::<ForceControlError>())?;
    m.add(
        "ForceControlConfigError",
        py.get_type::<ForceControlConfigError>(),
    )?;
    m.add("ForceControlFault", py.get_type::<ForceControlFault>())?;
    m.add("SimError", py.get_type::<SimError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("IdentificationError", py.get_type::<IdentificationError>())?;
    Ok(())
}
