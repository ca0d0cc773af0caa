//! Environment: planar surfaces with stiffness, damping and Coulomb + viscous friction.

/// A planar surface. The half-space behind the plane (against the normal) is solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// A point of the plane, mm.
    pub point_mm: [f64; 3],
    /// Unit outward normal (towards free space).
    pub normal: [f64; 3],
    /// Normal stiffness, N/mm.
    pub stiffness_n_per_mm: f64,
    /// Normal damping, N·s/mm (acts only while penetrating, never pulls).
    pub damping_n_s_per_mm: f64,
    /// Coulomb friction coefficient, 1.
    pub friction_coefficient: f64,
    /// Viscous tangential friction, N·s/mm.
    pub viscous_n_s_per_mm: f64,
    /// Speed below which Coulomb friction is regularised (linear), mm/s. Used only without a
    /// stick stiffness.
    pub stick_speed_mm_s: f64,
    /// Tangential stiffness of the sticking contact, N/mm (0: regularised Coulomb only). With
    /// it, [`Surface::contact_with_stick`] runs an elasto-plastic (reset-spring) friction law:
    /// the tangential force is `−k_t δ` (δ the tangential displacement from the stick anchor)
    /// while `k_t |δ| ≤ μ F_n`; beyond, the anchor is dragged along and the force is Coulomb
    /// `μ F_n`. Viscous friction acts on top.
    pub stick_stiffness_n_per_mm: f64,
    /// Stick anchor (state of [`Surface::contact_with_stick`]), mm; `None` out of contact.
    pub anchor_mm: Option<[f64; 3]>,
}

/// Contact result.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Contact {
    /// Penetration depth, mm (≤ 0: no contact).
    pub depth_mm: f64,
    /// Normal force magnitude, N (≥ 0).
    pub normal_n: f64,
    /// Force the surface exerts on the tool, N, base frame.
    pub force_on_tool_n: [f64; 3],
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Surface {
    /// A horizontal-normal plane through `point_mm` with `normal` (normalised here), given
    /// stiffness, no damping, no friction.
    #[must_use]
    pub fn new(point_mm: [f64; 3], normal: [f64; 3], stiffness_n_per_mm: f64) -> Self {
        let n = dot(&normal, &normal).sqrt();
        let normal = if n > 0.0 && n.is_finite() {
            [normal[0] / n, normal[1] / n, normal[2] / n]
        } else {
            [0.0, 0.0, 1.0]
        };
        Self {
            point_mm,
            normal,
            stiffness_n_per_mm,
            damping_n_s_per_mm: 0.0,
            friction_coefficient: 0.0,
            viscous_n_s_per_mm: 0.0,
            stick_speed_mm_s: 1.0,
            stick_stiffness_n_per_mm: 0.0,
            anchor_mm: None,
        }
    }

    /// As [`Surface::contact`], with the elasto-plastic stick law when
    /// `stick_stiffness_n_per_mm > 0` (updates the anchor; drops it when contact is lost).
    pub fn contact_with_stick(&mut self, p_mm: &[f64; 3], v_mm_s: &[f64; 3]) -> Contact {
        let kt = self.stick_stiffness_n_per_mm;
        if !(kt > 0.0 && kt.is_finite()) {
            return self.contact(p_mm, v_mm_s);
        }
        let mut c = self.contact_with_friction(p_mm, v_mm_s, 0.0);
        if c.normal_n <= 0.0 || !c.depth_mm.is_finite() {
            self.anchor_mm = None;
            return c;
        }
        let n = self.normal;
        let a = *self.anchor_mm.get_or_insert(*p_mm);
        let d = [p_mm[0] - a[0], p_mm[1] - a[1], p_mm[2] - a[2]];
        let dn = dot(&d, &n);
        let dt = [d[0] - dn * n[0], d[1] - dn * n[1], d[2] - dn * n[2]];
        let len = dot(&dt, &dt).sqrt();
        let limit = self.friction_coefficient * c.normal_n;
        let mut ft = kt * len;
        if ft > limit && len > 0.0 {
            // slip: drag the anchor so that the spring carries exactly μ F_n
            let keep = limit / kt / len;
            self.anchor_mm = Some([
                p_mm[0] - dt[0] * keep,
                p_mm[1] - dt[1] * keep,
                p_mm[2] - dt[2] * keep,
            ]);
            ft = limit;
        }
        if len > 0.0 {
            for k in 0..3 {
                c.force_on_tool_n[k] -= ft * dt[k] / len;
            }
        }
        c
    }

    /// Tilts the normal by `angle_rad` about the base x axis (the §5.2 tilted table).
    #[must_use]
    pub fn tilted_about_x(mut self, angle_rad: f64) -> Self {
        let (s, c) = angle_rad.sin_cos();
        let n = self.normal;
        self.normal = [n[0], c * n[1] - s * n[2], s * n[1] + c * n[2]];
        self
    }

    /// Contact force for a tool point at `p_mm` moving with `v_mm_s` (3.2 + damping + friction).
    #[must_use]
    pub fn contact(&self, p_mm: &[f64; 3], v_mm_s: &[f64; 3]) -> Contact {
        self.contact_with_friction(p_mm, v_mm_s, self.friction_coefficient)
    }

    /// [`Surface::contact`] with the Coulomb coefficient `mu` in place of the surface's (0 for
    /// the normal force and viscous friction alone, without copying the surface).
    #[inline]
    fn contact_with_friction(&self, p_mm: &[f64; 3], v_mm_s: &[f64; 3], mu: f64) -> Contact {
        let n = &self.normal;
        let r = [
            p_mm[0] - self.point_mm[0],
            p_mm[1] - self.point_mm[1],
            p_mm[2] - self.point_mm[2],
        ];
        let depth = -dot(&r, n);
        if depth.is_nan() || depth <= 0.0 {
            return Contact {
                depth_mm: depth,
                ..Contact::default()
            };
        }
        let vn = dot(v_mm_s, n);
        let fnorm = (self.stiffness_n_per_mm * depth - self.damping_n_s_per_mm * vn).max(0.0);
        let vt = [
            v_mm_s[0] - vn * n[0],
            v_mm_s[1] - vn * n[1],
            v_mm_s[2] - vn * n[2],
        ];
        let speed = dot(&vt, &vt).sqrt();
        let mut f = [fnorm * n[0], fnorm * n[1], fnorm * n[2]];
        if speed > 0.0 {
            let coul = mu * fnorm * (speed / self.stick_speed_mm_s).min(1.0);
            let mag = coul + self.viscous_n_s_per_mm * speed;
            for k in 0..3 {
                f[k] -= mag * vt[k] / speed;
            }
        }
        Contact {
            depth_mm: depth,
            normal_n: fnorm,
            force_on_tool_n: f,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spring_law_3_2_and_no_pull() {
        let s = Surface::new([0.0, 0.0, 30.0], [0.0, 0.0, -1.0], 64.0);
        let c = s.contact(&[0.0, 0.0, 30.5], &[0.0; 3]);
        assert!((c.normal_n - 32.0).abs() < 1e-12);
        assert!((c.force_on_tool_n[2] + 32.0).abs() < 1e-12);
        assert_eq!(s.contact(&[0.0, 0.0, 29.0], &[0.0; 3]).normal_n, 0.0);
        let mut d = s;
        d.damping_n_s_per_mm = 10.0;
        // leaving fast: damping may reduce the force to zero but never pull
        assert_eq!(
            d.contact(&[0.0, 0.0, 30.1], &[0.0, 0.0, -100.0]).normal_n,
            0.0
        );
    }

    #[test]
    fn sliding_friction_opposes_motion() {
        let mut s = Surface::new([0.0; 3], [0.0, 0.0, 1.0], 10.0);
        s.friction_coefficient = 0.3;
        s.viscous_n_s_per_mm = 0.01;
        let c = s.contact(&[0.0, 0.0, -4.0], &[0.0, 100.0, 0.0]);
        assert!((c.normal_n - 40.0).abs() < 1e-12);
        assert!((c.force_on_tool_n[1] + (12.0 + 1.0)).abs() < 1e-12);
        let t = Surface::new([0.0; 3], [0.0, 0.0, 1.0], 10.0).tilted_about_x(3f64.to_radians());
        // plane z = tan(3°)·y: the tilted table rises towards +y
        let y = 100.0;
        assert!(
            t.contact(&[0.0, y, y * 3f64.to_radians().tan() - 1e-6], &[0.0; 3])
                .depth_mm
                > 0.0
        );
        assert!(
            t.contact(&[0.0, y, y * 3f64.to_radians().tan() + 1e-6], &[0.0; 3])
                .depth_mm
                < 0.0
        );
        assert!((t.normal[2] - 3f64.to_radians().cos()).abs() < 1e-15);
    }

    #[test]
    fn stick_is_a_spring_until_mu_fn_then_coulomb() {
        let mut s = Surface::new([0.0; 3], [0.0, 0.0, 1.0], 10.0);
        s.friction_coefficient = 0.5;
        s.stick_stiffness_n_per_mm = 25.0;
        // 40 N normal; first contact sets the anchor
        let c = s.contact_with_stick(&[0.0, 0.0, -4.0], &[0.0; 3]);
        assert_eq!(c.force_on_tool_n[1], 0.0);
        // 0.4 mm along y: spring force 10 N < μ Fn = 20 N, opposing the displacement
        let c = s.contact_with_stick(&[0.0, 0.4, -4.0], &[0.0; 3]);
        assert!((c.force_on_tool_n[1] + 10.0).abs() < 1e-12);
        // 2 mm: slips, the force is limited to 20 N and the anchor follows
        let c = s.contact_with_stick(&[0.0, 2.0, -4.0], &[0.0; 3]);
        assert!((c.force_on_tool_n[1] + 20.0).abs() < 1e-12);
        assert!((s.anchor_mm.unwrap()[1] - 1.2).abs() < 1e-12);
        // back by 0.8 mm: the spring is relaxed exactly (no hysteresis jump)
        let c = s.contact_with_stick(&[0.0, 1.2, -4.0], &[0.0; 3]);
        assert!(c.force_on_tool_n[1].abs() < 1e-12);
        // lifting off drops the anchor
        let _ = s.contact_with_stick(&[0.0, 1.2, 1.0], &[0.0; 3]);
        assert_eq!(s.anchor_mm, None);
    }
}
