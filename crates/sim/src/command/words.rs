//! The words of `sim command SERVICE …` as a request.

use super::protocol::{Irb6CommandV1, kind};
use crate::error::SimError;

/// Parses the words of `sim command SERVICE …` into a request with sequence `seq`:
/// `set-force F_N` | `set-force-axes FX_N FY_N FZ_N` | `set-impedance AXIS M B K` |
/// `set-gains AXIS a1 a2 b1 b2 c1 c2 wp wd zeta omega` | `stop [smooth|abrupt|motor-off]`
/// (AXIS = x, y, z). Numbers are Rust `f64` text and must be finite (`nan`, `inf` are
/// refused here, before anything is sent; a run still rejects them from any other sender).
///
/// # Errors
/// [`SimError::Config`] (component `command`) naming the word that is wrong.
pub fn parse_command(words: &[String], seq: u64) -> Result<Irb6CommandV1, SimError> {
    let bad = |message: String| SimError::Config {
        component: "command",
        message,
    };
    let (verb, rest) = words.split_first().ok_or_else(|| {
        bad(
            "missing command: set-force, set-force-axes, set-impedance, set-gains or stop"
                .to_owned(),
        )
    })?;
    let nums = |w: &[String], names: &[&str]| -> Result<Vec<f64>, SimError> {
        if w.len() != names.len() {
            return Err(bad(format!(
                "`{verb}` takes {} values ({}), got {}",
                names.len(),
                names.join(" "),
                w.len()
            )));
        }
        w.iter()
            .zip(names)
            .map(|(x, n)| match x.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(bad(format!("`{verb}` {n} = `{x}`: not a finite number"))),
                Err(e) => Err(bad(format!("`{verb}` {n} = `{x}`: {e}"))),
            })
            .collect()
    };
    let axis = |w: Option<&String>| -> Result<u32, SimError> {
        match w.map(String::as_str) {
            Some("x") => Ok(0),
            Some("y") => Ok(1),
            Some("z") => Ok(2),
            Some(other) => Err(bad(format!(
                "`{verb}` axis must be x, y or z, got `{other}`"
            ))),
            None => Err(bad(format!("`{verb}` needs an axis: x, y or z"))),
        }
    };
    let mut c = Irb6CommandV1 {
        seq,
        ..Irb6CommandV1::default()
    };
    let fill = |c: &mut Irb6CommandV1, v: &[f64]| c.values[..v.len()].copy_from_slice(v);
    match verb.as_str() {
        "set-force" => {
            c.kind = kind::SET_FORCE;
            fill(&mut c, &nums(rest, &["pressing_force_n"])?);
        }
        "set-force-axes" => {
            c.kind = kind::SET_FORCE_AXES;
            fill(&mut c, &nums(rest, &["fx_n", "fy_n", "fz_n"])?);
        }
        "set-impedance" => {
            c.kind = kind::SET_IMPEDANCE;
            c.arg = axis(rest.first())?;
            fill(&mut c, &nums(&rest[1..], &["m", "b", "k"])?);
        }
        "set-gains" => {
            c.kind = kind::SET_GAINS;
            c.arg = axis(rest.first())?;
            let names = [
                "a1", "a2", "b1", "b2", "c1", "c2", "wp", "wd", "zeta", "omega",
            ];
            fill(&mut c, &nums(&rest[1..], &names)?);
        }
        "stop" => {
            c.kind = kind::STOP;
            c.arg = match rest.first().map(String::as_str) {
                None | Some("smooth") => 0,
                Some("abrupt") => 1,
                Some("motor-off") => 2,
                Some(o) => {
                    return Err(bad(format!("stop kind `{o}`: smooth, abrupt or motor-off")));
                }
            };
        }
        o => {
            return Err(bad(format!(
                "unknown command `{o}`: set-force, set-force-axes, set-impedance, set-gains or stop"
            )));
        }
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cli_words_parse() {
        let w = |s: &str| s.split(' ').map(str::to_owned).collect::<Vec<_>>();
        let c = parse_command(&w("set-force 30"), 7).unwrap();
        assert_eq!((c.seq, c.kind, c.values[0]), (7, kind::SET_FORCE, 30.0));
        let c = parse_command(&w("set-force-axes 10 -5 -40"), 1).unwrap();
        assert_eq!(c.values[..3], [10.0, -5.0, -40.0]);
        let c = parse_command(&w("set-impedance y 1 5 3"), 1).unwrap();
        assert_eq!((c.kind, c.arg, c.values[2]), (kind::SET_IMPEDANCE, 1, 3.0));
        let c = parse_command(&w("set-gains z 1 2 3 4 5 6 7 8 9 10"), 1).unwrap();
        assert_eq!((c.arg, c.values[9]), (2, 10.0));
        for nonfinite in ["set-force nan", "set-force inf", "set-force-axes 1 -inf 2"] {
            let e = parse_command(&w(nonfinite), 1).unwrap_err().to_string();
            assert!(e.contains("not a finite number"), "{e}");
        }
        assert_eq!(parse_command(&w("stop motor-off"), 1).unwrap().arg, 2);
        for bad in [
            "set-force",
            "set-force x",
            "set-impedance w 1 2 3",
            "stop hard",
            "jump 1",
        ] {
            assert!(parse_command(&w(bad), 1).is_err(), "{bad}");
        }
    }
}
