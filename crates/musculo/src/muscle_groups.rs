//! Muscle groups of the knee by lenhart2015's muscle names (Lenhart et al. 2015, right leg),
//! for summing a run's muscle forces by group: the quadriceps, the hamstrings and the
//! gastrocnemius.
//!
//! | group | muscles |
//! |---|---|
//! | quadriceps | `recfem_r` (rectus femoris), `vasint_r`, `vaslat_r`, `vasmed_r` (vastus intermedius, lateralis, medialis) |
//! | hamstrings | `semimem_r` (semimembranosus), `semiten_r` (semitendinosus), `bflh_r`, `bfsh_r` (biceps femoris long and short head) |
//! | gastrocnemius | `gasmed_r`, `gaslat_r` (medial and lateral head) |
//!
//! A group is summed only when the model has every one of its muscles: a model that lacks one
//! gets no sum for that group (a partial sum would understate it), and [`group_members`] names
//! the muscles it lacks.

/// The knee's muscle groups: (group name, its muscles by lenhart2015's names).
pub const KNEE_MUSCLE_GROUPS: [(&str, &[&str]); 3] = [
    (
        "quadriceps",
        &["recfem_r", "vasint_r", "vaslat_r", "vasmed_r"],
    ),
    (
        "hamstrings",
        &["semimem_r", "semiten_r", "bflh_r", "bfsh_r"],
    ),
    ("gastrocnemius", &["gasmed_r", "gaslat_r"]),
];

/// The indices into `muscles` (a model's muscle names) of `group`'s members, or the members
/// `muscles` lacks.
///
/// # Errors
/// The names of the members not in `muscles`, in the group's order.
pub fn group_members(group: &[&str], muscles: &[String]) -> Result<Vec<usize>, Vec<String>> {
    let mut found = Vec::with_capacity(group.len());
    let mut missing = Vec::new();
    for &m in group {
        match muscles.iter().position(|n| n == m) {
            Some(i) => found.push(i),
            None => missing.push(m.to_string()),
        }
    }
    if missing.is_empty() {
        Ok(found)
    } else {
        Err(missing)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn members_are_found_by_name_and_missing_ones_named() {
        let names: Vec<String> = ["vasmed_r", "recfem_r", "vaslat_r", "vasint_r", "gasmed_r"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            group_members(KNEE_MUSCLE_GROUPS[0].1, &names),
            Ok(vec![1, 3, 2, 0])
        );
        assert_eq!(
            group_members(KNEE_MUSCLE_GROUPS[2].1, &names),
            Err(vec!["gaslat_r".to_string()])
        );
    }

    #[test]
    fn every_member_is_a_muscle_of_lenhart2015() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/data/lenhart2015/lenhart2015.osim"
        );
        let model = crate::read_model(path).unwrap();
        let names: Vec<String> = model.muscles.iter().map(|m| m.name.clone()).collect();
        for (group, members) in KNEE_MUSCLE_GROUPS {
            assert!(group_members(members, &names).is_ok(), "{group}");
        }
    }
}
