//! The numbers of Fregly et al. 2008 (J Orthop Res 26:1173-1179), Tables 1-4, as given in
//! papers.md B: the maximum % change of the maximum contact force / peak pressure / contact
//! area, per row.

/// Table 1 (all DOFs prescribed, +-0.1 mm or deg): (row, [force, pressure, area] %).
pub const TABLE1: [(&str, [f64; 3]); 6] = [
    ("AP", [8.6, 2.5, 6.8]),
    ("SI", [204.2, 100.0, 117.4]),
    ("ML", [7.1, 3.7, 6.6]),
    ("VV", [76.7, 24.7, 49.5]),
    ("IE", [3.6, 0.9, 3.3]),
    ("FE", [13.3, 3.7, 10.9]),
];

/// Table 2 (all DOFs prescribed, +-0.5 mm or deg).
pub const TABLE2: [(&str, [f64; 3]); 6] = [
    ("AP", [64.3, 11.9, 111.8]),
    ("SI", [1156.6, 107.8, 577.8]),
    ("ML", [102.8, 29.5, 66.7]),
    ("VV", [411.0, 100.0, 244.5]),
    ("IE", [17.6, 5.0, 13.9]),
    ("FE", [68.5, 21.9, 45.8]),
];

/// Table 3 (SI, VV, ML load-controlled, +-0.5 on AP, IE, FE).
pub const TABLE3: [(&str, [f64; 3]); 3] = [
    ("AP", [2.9, 0.5, 1.9]),
    ("IE", [2.5, 1.3, 1.4]),
    ("FE", [0.5, 0.0, 1.6]),
];

/// Table 4 (load control, constant medial-lateral split).
pub const TABLE4: [(&str, [f64; 3]); 2] =
    [("50-50", [16.1, 5.1, 6.3]), ("70-30", [35.8, 12.0, 26.4])];

/// The paper's value for `row` of table `table` (1-4).
pub fn value(table: usize, row: &str) -> Option<[f64; 3]> {
    let rows: &[(&str, [f64; 3])] = match table {
        1 => &TABLE1,
        2 => &TABLE2,
        3 => &TABLE3,
        4 => &TABLE4,
        _ => return None,
    };
    rows.iter().find(|(r, _)| *r == row).map(|(_, v)| *v)
}

/// Lift-off in analysis 2 "for all DOFs but ML"; none in analysis 3 (papers.md B).
pub const LIFTOFF_ANALYSIS2: [&str; 5] = ["AP", "SI", "VV", "IE", "FE"];

/// The bound of "nearly insensitive" under load control: the largest cell of Table 3 is
/// 2.9 %, "<= 3 %" in papers.md B's conclusions.
pub const LOAD_CONTROL_BOUND_PCT: f64 = 3.0;
