//! Units of the FMU variables, as modelDescription.xml's `UnitDefinitions` need them: a name
//! and the exponents of the SI base units (kg, m, s, A) and of rad.

/// A unit: exponents of kg, m, s, A and rad, and a name (`None`: made from the exponents).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Unit {
    /// A conventional name (`Ohm`, `V`, `N.m`, ...) instead of the one of [`Unit::name`]'s rule.
    named: Option<&'static str>,
    /// Exponents of kg, m, s, A, rad.
    pub exp: [i8; 5],
}

const fn u(kg: i8, m: i8, s: i8, a: i8, rad: i8) -> Unit {
    Unit {
        named: None,
        exp: [kg, m, s, a, rad],
    }
}

const fn named(name: &'static str, kg: i8, m: i8, s: i8, a: i8, rad: i8) -> Unit {
    Unit {
        named: Some(name),
        exp: [kg, m, s, a, rad],
    }
}

impl Unit {
    /// Dimensionless.
    pub const ONE: Unit = named("1", 0, 0, 0, 0, 0);
    /// Second.
    pub const S: Unit = u(0, 0, 1, 0, 0);
    /// Metre.
    pub const M: Unit = u(0, 1, 0, 0, 0);
    /// Kilogram.
    pub const KG: Unit = u(1, 0, 0, 0, 0);
    /// kg·m².
    pub const KG_M2: Unit = u(1, 2, 0, 0, 0);
    /// kg/m.
    pub const KG_PER_M: Unit = u(1, -1, 0, 0, 0);
    /// s/m.
    pub const S_PER_M: Unit = u(0, -1, 1, 0, 0);
    /// m/s.
    pub const M_PER_S: Unit = u(0, 1, -1, 0, 0);
    /// m/s².
    pub const M_PER_S2: Unit = u(0, 1, -2, 0, 0);
    /// Radian.
    pub const RAD: Unit = u(0, 0, 0, 0, 1);
    /// 1/rad.
    pub const PER_RAD: Unit = u(0, 0, 0, 0, -1);
    /// rad/s.
    pub const RAD_PER_S: Unit = u(0, 0, -1, 0, 1);
    /// rad/s².
    pub const RAD_PER_S2: Unit = u(0, 0, -2, 0, 1);
    /// N/rad (cornering stiffness).
    pub const N_PER_RAD: Unit = named("N/rad", 1, 1, -2, 0, -1);
    /// rad/N (compliance steer).
    pub const RAD_PER_N: Unit = named("rad/N", -1, -1, 2, 0, 1);
    /// N·m.
    pub const NM: Unit = named("N.m", 1, 2, -2, 0, 0);
    /// N·m·s/rad (viscous friction).
    pub const NMS_PER_RAD: Unit = named("N.m.s/rad", 1, 2, -1, 0, -1);
    /// Ampere.
    pub const AMPERE: Unit = u(0, 0, 0, 1, 0);
    /// Volt.
    pub const VOLT: Unit = named("V", 1, 2, -3, -1, 0);
    /// Volt-second (flux linkage).
    pub const VOLT_SECOND: Unit = named("V.s", 1, 2, -2, -1, 0);
    /// Ohm.
    pub const OHM: Unit = named("Ohm", 1, 2, -3, -2, 0);
    /// Henry.
    pub const HENRY: Unit = named("H", 1, 2, -2, -2, 0);

    /// The quotient (named by its exponents).
    pub fn over(self, o: Unit) -> Unit {
        let mut e = self.exp;
        for (a, b) in e.iter_mut().zip(o.exp) {
            *a -= b;
        }
        Unit {
            named: None,
            exp: e,
        }
    }

    /// The product (named by its exponents).
    pub fn times(self, o: Unit) -> Unit {
        let mut e = self.exp;
        for (a, b) in e.iter_mut().zip(o.exp) {
            *a += b;
        }
        Unit {
            named: None,
            exp: e,
        }
    }

    /// The name in modelDescription.xml: the conventional one, or the factors of the
    /// exponents in Modelica's style (`rad/s2`, `kg.m2`, `m2/(s3.rad)`), `1` if none.
    pub fn name(&self) -> String {
        if let Some(n) = self.named {
            return n.to_string();
        }
        let symbols = ["kg", "m", "s", "A", "rad"];
        let factor = |s: &str, e: i8| {
            if e == 1 {
                s.to_string()
            } else {
                format!("{s}{e}")
            }
        };
        let num: Vec<String> = symbols
            .iter()
            .zip(self.exp)
            .filter(|(_, e)| *e > 0)
            .map(|(s, e)| factor(s, e))
            .collect();
        let den: Vec<String> = symbols
            .iter()
            .zip(self.exp)
            .filter(|(_, e)| *e < 0)
            .map(|(s, e)| factor(s, -e))
            .collect();
        let top = if num.is_empty() {
            "1".to_string()
        } else {
            num.join(".")
        };
        match den.len() {
            0 => top,
            1 => format!("{top}/{}", den.join(".")),
            _ => format!("{top}/({})", den.join(".")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_the_exponents() {
        assert_eq!(Unit::RAD_PER_S2.name(), "rad/s2");
        assert_eq!(Unit::KG_M2.name(), "kg.m2");
        assert_eq!(Unit::RAD_PER_S2.over(Unit::RAD_PER_S2).name(), "1");
        assert_eq!(Unit::M_PER_S.over(Unit::M_PER_S2).name(), "s");
        assert_eq!(Unit::M_PER_S2.over(Unit::RAD_PER_S).name(), "m/(s.rad)");
        assert_eq!(Unit::RAD_PER_S2.times(Unit::M_PER_S).name(), "m.rad/s3");
        assert_eq!(Unit::OHM.name(), "Ohm");
        assert_eq!(Unit::NM.exp, [1, 2, -2, 0, 0]);
    }
}
