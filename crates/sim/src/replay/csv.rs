//! The bus trace as CSV, a format a small driver shim on a real ISA-bus PC can write
//! (`docs/bus-trace.md`, "CSV trace"): one line per port access,
//! `variant,segment,index,segment_t_ns,port,dir,value,dt_ns`, with `segment` one of `startup`,
//! `setup`, `cycle`, `port` and `value` in hex (`0x0320`, `0x1f`) or decimal, `dir` `r` or
//! `w`; consecutive lines of the same (variant, segment, index) form one segment. Lines
//! starting with `#` are comments; `# scenario = NAME` names the scenario. A CSV trace carries
//! no state records: its replay checks the writes only.

use std::fmt::Write as _;

use hal_isreg::trace::{BusAccess, Dir, SegmentHeader, SegmentKind};

use super::read::{Recording, Segment, VariantRecording};
use crate::error::SimError;

/// The header line of a CSV trace.
pub const CSV_HEADER: &str = "variant,segment,index,segment_t_ns,port,dir,value,dt_ns";

/// `rec`'s bus trace as CSV (its state messages are not part of it).
#[must_use]
pub fn trace_to_csv(rec: &Recording) -> String {
    let mut s = format!(
        "# irb6 bus trace v1\n# scenario = {}\n{CSV_HEADER}\n",
        rec.scenario
    );
    for (v, vr) in rec.variants.iter().enumerate() {
        for seg in &vr.segments {
            let h = seg.header;
            for a in &seg.accesses {
                let d = if a.dir == Dir::Write { 'w' } else { 'r' };
                let _ = writeln!(
                    s,
                    "{v},{},{},{},{:#06x},{d},{:#04x},{}",
                    h.kind.name(),
                    h.index,
                    h.t_ns,
                    a.port,
                    a.value,
                    a.dt_ns
                );
            }
        }
    }
    s
}

fn num(text: &str) -> Option<u64> {
    let t = text.trim();
    match t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
        Some(h) => u64::from_str_radix(h, 16).ok(),
        None => t.parse().ok(),
    }
}

/// Reads a CSV trace (`file` names it in errors).
///
/// # Errors
/// [`SimError::Invalid`] with the file, the line, the column's name, the value and why (a
/// missing column, a number out of range, an unknown segment kind or direction, segments of a
/// variant out of order); [`SimError::Parse`] for a wrong header.
pub fn trace_from_csv(text: &str, file: &str) -> Result<Recording, SimError> {
    let mut rec = Recording::default();
    let mut header_seen = false;
    for (i, line) in text.lines().enumerate() {
        let ln = i + 1;
        let l = line.trim();
        if l.is_empty() {
            continue;
        }
        if let Some(c) = l.strip_prefix('#') {
            if let Some((k, v)) = c.split_once('=')
                && k.trim() == "scenario"
            {
                v.trim().clone_into(&mut rec.scenario);
            }
            continue;
        }
        if !header_seen {
            if l != CSV_HEADER {
                return Err(SimError::Parse {
                    file: file.to_owned(),
                    line: ln,
                    column: 1,
                    message: format!("expected the header `{CSV_HEADER}`"),
                });
            }
            header_seen = true;
            continue;
        }
        push_line(&mut rec, l, file, ln)?;
    }
    Ok(rec)
}

fn push_line(rec: &mut Recording, l: &str, file: &str, ln: usize) -> Result<(), SimError> {
    let cols: Vec<&str> = l.split(',').collect();
    let names = CSV_HEADER.split(',').collect::<Vec<_>>();
    let bad = |k: usize, reason: &'static str| SimError::Invalid {
        file: file.to_owned(),
        line: ln,
        field: names[k].to_owned(),
        value: cols.get(k).unwrap_or(&"").to_string(),
        unit: if k == 3 || k == 7 { "ns" } else { "" },
        reason,
    };
    if cols.len() != names.len() {
        return Err(bad(cols.len().min(names.len() - 1), "expected 8 columns"));
    }
    let field = |k: usize, max: u64| {
        num(cols[k])
            .filter(|&x| x <= max)
            .ok_or_else(|| bad(k, "not a number in range"))
    };
    let variant = field(0, 1 << 16)? as usize;
    let kind = match cols[1].trim() {
        "startup" => SegmentKind::Startup,
        "setup" => SegmentKind::SetupCycle,
        "cycle" => SegmentKind::Cycle,
        _ => return Err(bad(1, "not startup, setup or cycle")),
    };
    let index = field(2, u64::from(u32::MAX))? as u32;
    let t_ns = field(3, u64::MAX)?;
    let port = field(4, 0xFFFF)? as u16;
    let dir = match cols[5].trim() {
        "r" => Dir::Read,
        "w" => Dir::Write,
        _ => return Err(bad(5, "not r or w")),
    };
    let value = field(6, 0xFF)? as u8;
    let dt_ns = field(7, u64::from(u32::MAX))? as u32;
    if variant < rec.variants.len().saturating_sub(1) {
        return Err(bad(0, "variants must come in order"));
    }
    if rec.variants.len() <= variant {
        rec.variants
            .resize_with(variant + 1, VariantRecording::default);
    }
    let segs = &mut rec.variants[variant].segments;
    let same = segs
        .last()
        .is_some_and(|s| s.header.kind == kind && s.header.index == index);
    if !same {
        segs.push(Segment {
            header: SegmentHeader {
                kind,
                overflowed: false,
                index,
                t_ns,
                count: 0,
            },
            accesses: Vec::new(),
        });
    }
    if let Some(s) = segs.last_mut() {
        s.accesses.push(BusAccess {
            port,
            dir,
            value,
            dt_ns,
        });
        s.header.count += 1;
    }
    Ok(())
}
