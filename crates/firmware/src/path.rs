//! Cartesian paths (line, circle) with a trapezoidal speed profile along the path.

use crate::error::CommandError;

/// A Cartesian path, relative to the tool point where it starts (so that a force-control
/// command can start it wherever contact happened).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Path {
    /// A straight line by `delta_mm` (base axes) at `speed_mm_s`.
    Line {
        /// Displacement, mm.
        delta_mm: [f64; 3],
        /// Cruise speed, mm/s.
        speed_mm_s: f64,
    },
    /// A circular arc in the xy plane (height kept) around `start + center_offset_mm`, through
    /// `sweep_rad` (positive = counter-clockwise seen from +z) at `speed_mm_s`.
    Circle {
        /// Centre relative to the start point, mm (x, y).
        center_offset_mm: [f64; 2],
        /// Swept angle, rad (±; several turns allowed).
        sweep_rad: f64,
        /// Cruise speed along the arc, mm/s.
        speed_mm_s: f64,
    },
}

/// Trapezoidal (or triangular) profile of the arc length: `s(t)` for a length `len`, cruise
/// speed `v`, acceleration `a`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Profile {
    len: f64,
    v: f64,
    a: f64,
    t_acc: f64,
    t_total: f64,
}

impl Profile {
    pub(crate) fn new(len: f64, v: f64, a: f64) -> Self {
        // triangle when the cruise speed is not reached
        let v = if len < v * v / a {
            libm::sqrt(len * a)
        } else {
            v
        };
        let t_acc = if a > 0.0 { v / a } else { 0.0 };
        let t_total = if v > 0.0 { len / v + t_acc } else { 0.0 };
        Self {
            len,
            v,
            a,
            t_acc,
            t_total,
        }
    }

    pub(crate) fn duration_s(&self) -> f64 {
        self.t_total
    }

    /// Arc length at time `t`, mm.
    pub(crate) fn s(&self, t: f64) -> f64 {
        if !(t > 0.0) {
            return 0.0;
        }
        if t >= self.t_total {
            return self.len;
        }
        if t < self.t_acc {
            0.5 * self.a * t * t
        } else if t <= self.t_total - self.t_acc {
            0.5 * self.a * self.t_acc * self.t_acc + self.v * (t - self.t_acc)
        } else {
            let r = self.t_total - t;
            self.len - 0.5 * self.a * r * r
        }
    }
}

/// A path bound to its start point and profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PathRun {
    path: Path,
    start_mm: [f64; 3],
    center_mm: [f64; 2],
    radius_mm: f64,
    phi0_rad: f64,
    dir: f64,
    profile: Profile,
}

impl Path {
    /// Checks the parameters (finite, speed in (0, max], circle radius ≥ 1 mm).
    ///
    /// # Errors
    /// [`CommandError::NonFinite`] or [`CommandError::OutOfRange`].
    pub fn validate(&self, max_speed_mm_s: f64) -> Result<(), CommandError> {
        let speed = match *self {
            Self::Line {
                delta_mm,
                speed_mm_s,
            } => {
                if delta_mm.iter().any(|v| !v.is_finite()) {
                    return Err(CommandError::NonFinite {
                        field: "path.delta_mm",
                    });
                }
                speed_mm_s
            }
            Self::Circle {
                center_offset_mm,
                sweep_rad,
                speed_mm_s,
            } => {
                if center_offset_mm.iter().any(|v| !v.is_finite()) {
                    return Err(CommandError::NonFinite {
                        field: "path.center_offset_mm",
                    });
                }
                if !sweep_rad.is_finite() {
                    return Err(CommandError::NonFinite {
                        field: "path.sweep_rad",
                    });
                }
                let r = libm::hypot(center_offset_mm[0], center_offset_mm[1]);
                if r < 1.0 {
                    return Err(CommandError::OutOfRange {
                        field: "path.circle_radius_mm",
                        value: r,
                        min: 1.0,
                        max: f64::INFINITY,
                    });
                }
                speed_mm_s
            }
        };
        if !(speed.is_finite() && speed > 0.0 && speed <= max_speed_mm_s) {
            return Err(CommandError::OutOfRange {
                field: "path.speed_mm_s",
                value: speed,
                min: 0.0,
                max: max_speed_mm_s,
            });
        }
        Ok(())
    }

    /// The end point for a start point, mm.
    #[must_use]
    pub fn end_point_mm(&self, start_mm: [f64; 3]) -> [f64; 3] {
        PathRun::new(*self, start_mm, 1.0).point_at(f64::INFINITY)
    }
}

impl PathRun {
    pub(crate) fn new(path: Path, start_mm: [f64; 3], accel_mm_s2: f64) -> Self {
        match path {
            Path::Line {
                delta_mm,
                speed_mm_s,
            } => {
                let len = libm::sqrt(delta_mm.iter().map(|d| d * d).sum::<f64>());
                Self {
                    path,
                    start_mm,
                    center_mm: [0.0; 2],
                    radius_mm: 0.0,
                    phi0_rad: 0.0,
                    dir: 1.0,
                    profile: Profile::new(len, speed_mm_s, accel_mm_s2),
                }
            }
            Path::Circle {
                center_offset_mm,
                sweep_rad,
                speed_mm_s,
            } => {
                let c = [
                    start_mm[0] + center_offset_mm[0],
                    start_mm[1] + center_offset_mm[1],
                ];
                let r = libm::hypot(center_offset_mm[0], center_offset_mm[1]);
                let phi0 = libm::atan2(-center_offset_mm[1], -center_offset_mm[0]);
                Self {
                    path,
                    start_mm,
                    center_mm: c,
                    radius_mm: r,
                    phi0_rad: phi0,
                    dir: if sweep_rad < 0.0 { -1.0 } else { 1.0 },
                    profile: Profile::new(r * sweep_rad.abs(), speed_mm_s, accel_mm_s2),
                }
            }
        }
    }

    pub(crate) fn duration_s(&self) -> f64 {
        self.profile.duration_s()
    }

    /// The path point at time `t` after the start, mm.
    pub(crate) fn point_at(&self, t: f64) -> [f64; 3] {
        let s = self.profile.s(t);
        match self.path {
            Path::Line { delta_mm, .. } => {
                let len = self.profile.len;
                let k = if len > 0.0 { s / len } else { 0.0 };
                [
                    self.start_mm[0] + k * delta_mm[0],
                    self.start_mm[1] + k * delta_mm[1],
                    self.start_mm[2] + k * delta_mm[2],
                ]
            }
            Path::Circle { .. } => {
                let phi = self.phi0_rad + self.dir * s / self.radius_mm;
                let (sn, cs) = (libm::sin(phi), libm::cos(phi));
                [
                    self.center_mm[0] + self.radius_mm * cs,
                    self.center_mm[1] + self.radius_mm * sn,
                    self.start_mm[2],
                ]
            }
        }
    }

    /// Distance of `p` from the ideal geometric path (line segment or circle), mm.
    #[cfg(test)]
    pub(crate) fn geometric_error_mm(&self, p: [f64; 3]) -> f64 {
        match self.path {
            Path::Line { delta_mm, .. } => {
                let d = [
                    p[0] - self.start_mm[0],
                    p[1] - self.start_mm[1],
                    p[2] - self.start_mm[2],
                ];
                let len2: f64 = delta_mm.iter().map(|x| x * x).sum();
                let k = if len2 > 0.0 {
                    ((d[0] * delta_mm[0] + d[1] * delta_mm[1] + d[2] * delta_mm[2]) / len2)
                        .clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let e = [
                    d[0] - k * delta_mm[0],
                    d[1] - k * delta_mm[1],
                    d[2] - k * delta_mm[2],
                ];
                libm::sqrt(e.iter().map(|x| x * x).sum())
            }
            Path::Circle { .. } => {
                let r = libm::hypot(p[0] - self.center_mm[0], p[1] - self.center_mm[1]);
                libm::hypot(r - self.radius_mm, p[2] - self.start_mm[2])
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_reaches_length_with_continuous_speed() {
        let p = Profile::new(100.0, 50.0, 500.0);
        // t_acc = 0.1 s, cruise 1.9 s, total 2.1 s
        assert!((p.duration_s() - 2.1).abs() < 1e-12);
        assert_eq!(p.s(0.0), 0.0);
        assert!((p.s(0.1) - 2.5).abs() < 1e-12);
        assert!((p.s(2.1) - 100.0).abs() < 1e-12);
        assert!((p.s(1.05) - 50.0).abs() < 1e-9, "symmetric");
        let dt = 1e-4;
        let mut vmax: f64 = 0.0;
        let mut t = 0.0;
        while t < 2.2 {
            let v = (p.s(t + dt) - p.s(t)) / dt;
            assert!(v <= 50.0 + 1e-6);
            vmax = vmax.max(v);
            t += dt;
        }
        assert!((vmax - 50.0).abs() < 1e-3);
        // triangle
        let q = Profile::new(1.0, 50.0, 500.0);
        assert!((q.duration_s() - 2.0 * libm::sqrt(1.0 / 500.0)).abs() < 1e-12);
        assert!((q.s(10.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn circle_starts_at_start_and_stays_on_radius() {
        let path = Path::Circle {
            center_offset_mm: [0.0, 50.0],
            sweep_rad: core::f64::consts::PI,
            speed_mm_s: 30.0,
        };
        let run = PathRun::new(path, [700.0, 0.0, 300.0], 200.0);
        let p0 = run.point_at(0.0);
        assert!(
            p0.iter()
                .zip([700.0, 0.0, 300.0])
                .all(|(a, b)| (a - b).abs() < 1e-9)
        );
        let end = run.point_at(run.duration_s() + 1.0);
        assert!((end[0] - 700.0).abs() < 1e-9 && (end[1] - 100.0).abs() < 1e-9);
        for i in 0..100 {
            let p = run.point_at(run.duration_s() * f64::from(i) / 100.0);
            assert!(run.geometric_error_mm(p) < 1e-9);
        }
        assert_eq!(path.end_point_mm([700.0, 0.0, 300.0])[2], 300.0);
    }

    #[test]
    fn validation_rejects_bad_paths() {
        let bad = Path::Line {
            delta_mm: [f64::NAN, 0.0, 0.0],
            speed_mm_s: 10.0,
        };
        assert!(matches!(
            bad.validate(1000.0),
            Err(CommandError::NonFinite { .. })
        ));
        let fast = Path::Line {
            delta_mm: [1.0, 0.0, 0.0],
            speed_mm_s: 2000.0,
        };
        assert!(matches!(
            fast.validate(1000.0),
            Err(CommandError::OutOfRange { .. })
        ));
        let tiny = Path::Circle {
            center_offset_mm: [0.1, 0.0],
            sweep_rad: 1.0,
            speed_mm_s: 10.0,
        };
        assert!(tiny.validate(1000.0).is_err());
    }
}
