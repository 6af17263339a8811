//! Which arm description a program was written for: its name, its hash and every value,
//! recorded in the preamble by the planners, and what differs on another description.

use crate::{Program, ProgramArm, Tick, arm_hash};

/// The preamble key of the description's values (`key=value`, space separated).
pub const ARM_VALUES_KEY: &str = "arm-values";

/// The description's values in one line: `key=value` pairs, space separated, sorted by
/// key ([`ProgramArm::arm_fields`]; values with a space or `=` in them are left out, and
/// none has).
pub fn arm_values<A: ProgramArm + ?Sized>(arm: &A) -> String {
    arm.arm_fields()
        .into_iter()
        .filter(|(_, v)| !v.contains(char::is_whitespace) && !v.contains('='))
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Records `arm` as the description `program` is written for: `arm` (its name),
/// `arm-hash` ([`arm_hash`]) and `arm-values` ([`arm_values`]).
pub fn record_arm<A: ProgramArm>(program: &mut Program<A::Tick>, arm: &A) {
    program.set_meta("arm", arm.arm_name());
    program.set_meta("arm-hash", &arm_hash(arm));
    program.set_meta(ARM_VALUES_KEY, &arm_values(arm));
}

/// The differing values a message names; the rest are counted.
const SHOWN: usize = 12;

/// One value that differs between the recorded description and another.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Changed {
    /// The dotted key (`servo.base.sign`).
    pub key: String,
    /// As recorded (`None`: the recorded description has no such value).
    pub recorded: Option<String>,
    /// In the other description (`None`: it has no such value).
    pub now: Option<String>,
}

/// A program written for another description than the one at hand.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OtherArm {
    /// The recorded description's name (`unnamed` when the program gives none).
    pub recorded_name: String,
    /// Its hash.
    pub recorded_hash: String,
    /// The description at hand.
    pub name: String,
    /// Its hash.
    pub hash: String,
    /// The values that differ, when the program records them (`None`: it records only
    /// the name and hash, as programs written before the values were recorded do).
    pub changed: Option<Vec<Changed>>,
}

impl std::fmt::Display for OtherArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "written for the arm description {:?} ({}), not {:?} ({}): ",
            self.recorded_name, self.recorded_hash, self.name, self.hash
        )?;
        match &self.changed {
            None => write!(
                f,
                "the program records only the description's name and hash, so what changed cannot be named"
            ),
            Some(c) if c.is_empty() && self.recorded_name != self.name => {
                write!(f, "only the name differs")
            }
            Some(c) if c.is_empty() => write!(
                f,
                "the recorded values are the same, but the hash is not (the program was edited?)"
            ),
            Some(c) => {
                let show = |v: &Option<String>| v.clone().unwrap_or_else(|| "(none)".into());
                let list: Vec<String> = c
                    .iter()
                    .take(SHOWN)
                    .map(|x| format!("{} {} → {}", x.key, show(&x.recorded), show(&x.now)))
                    .collect();
                write!(f, "{} value(s) differ: {}", c.len(), list.join(", "))?;
                if c.len() > SHOWN {
                    write!(f, " and {} more", c.len() - SHOWN)?;
                }
                Ok(())
            }
        }
    }
}

impl<T: Tick> Program<T> {
    /// How the description this program was written for differs from `arm`; `None` when
    /// it is `arm` (same hash) or the program does not say (no `arm-hash`).
    pub fn written_for_other<A: ProgramArm<Tick = T>>(&self, arm: &A) -> Option<OtherArm> {
        let recorded_hash = self.meta("arm-hash")?;
        let hash = arm_hash(arm);
        if recorded_hash == hash {
            return None;
        }
        let changed = self.meta(ARM_VALUES_KEY).map(|values| {
            let recorded: Vec<(&str, &str)> = values
                .split_whitespace()
                .filter_map(|kv| kv.split_once('='))
                .collect();
            let now = arm.arm_fields();
            let mut changed = Vec::new();
            for (k, v) in &recorded {
                match now.iter().find(|(nk, _)| nk == k) {
                    Some((_, nv)) if nv == v => {}
                    found => changed.push(Changed {
                        key: (*k).to_string(),
                        recorded: Some((*v).to_string()),
                        now: found.map(|(_, nv)| nv.clone()),
                    }),
                }
            }
            for (k, v) in &now {
                if !recorded.iter().any(|(rk, _)| rk == k) {
                    changed.push(Changed {
                        key: k.clone(),
                        recorded: None,
                        now: Some(v.clone()),
                    });
                }
            }
            changed
        });
        Some(OtherArm {
            recorded_name: self.meta("arm").unwrap_or("unnamed").to_string(),
            recorded_hash: recorded_hash.to_string(),
            name: arm.arm_name().to_string(),
            hash,
            changed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arm::Arm;

    fn flipped() -> Arm {
        let text = Arm::nominal()
            .to_toml()
            .replacen("sign = -1", "sign = 1", 1)
            .replace("name = \"Pioneer Arm (nominal)\"", "name = \"flipped\"");
        Arm::from_toml_str(&text, "flipped.toml").expect("a valid description")
    }

    #[test]
    fn the_same_description_is_not_another() {
        let arm = Arm::nominal();
        let mut p = Program::default();
        record_arm(&mut p, &arm);
        assert_eq!(p.written_for_other(&arm), None);
        // A program that records nothing is not refused for it.
        assert_eq!(Program::default().written_for_other(&arm), None);
    }

    #[test]
    fn another_description_names_exactly_the_changed_values() {
        let mut p = Program::default();
        record_arm(&mut p, &Arm::nominal());
        let other = p.written_for_other(&flipped()).expect("another arm");
        assert_eq!(other.recorded_name, "Pioneer Arm (nominal)");
        assert_eq!(other.name, "flipped");
        assert_eq!(
            other.changed,
            Some(vec![Changed {
                key: "servo.base.sign".into(),
                recorded: Some("-1".into()),
                now: Some("1".into()),
            }])
        );
        assert!(
            other
                .to_string()
                .ends_with("1 value(s) differ: servo.base.sign -1 → 1"),
            "{other}"
        );
        // Every value is recorded: the recorded line reads back to every field.
        let values = p.meta(ARM_VALUES_KEY).unwrap_or_default();
        assert_eq!(
            values.split_whitespace().count(),
            Arm::nominal().fields().len()
        );
    }

    #[test]
    fn a_garbled_record_names_a_dozen_values_and_counts_the_rest() {
        let arm = Arm::nominal();
        let mut p = Program::default();
        record_arm(&mut p, &arm);
        p.set_meta("arm-hash", "fnv1a64:0000000000000000");
        p.set_meta(ARM_VALUES_KEY, "garbage");
        let other = p.written_for_other(&arm).expect("another arm");
        let n = arm.fields().len();
        assert_eq!(other.changed.as_ref().map(Vec::len), Some(n));
        let words = other.to_string();
        assert!(
            words.contains("→ 127") && words.contains("(none) →"),
            "{words}"
        );
        assert!(
            words.ends_with(&format!(" and {} more", n - SHOWN)),
            "{words}"
        );
    }

    #[test]
    fn a_program_with_only_the_hash_says_the_values_are_unknown() {
        let mut p = Program::default();
        p.set_meta("arm", "old");
        p.set_meta("arm-hash", "fnv1a64:0000000000000000");
        let other = p.written_for_other(&Arm::nominal()).expect("another arm");
        assert_eq!(other.changed, None);
        assert!(other.to_string().contains("cannot be named"), "{other}");
    }
}
