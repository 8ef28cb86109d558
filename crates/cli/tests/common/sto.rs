//! The parts of an OpenSim storage file the CLI tests look at, read by hand (not by
//! arthro-data's reader, whose output the tests check).

use std::path::Path;

/// The header above `endheader`, the column names and the number of data rows of `path`.
pub fn sto_columns(path: &Path) -> (String, Vec<String>, usize) {
    let text = std::fs::read_to_string(path).unwrap();
    let (head, body) = text.split_once("endheader\n").unwrap();
    let mut lines = body.lines();
    let cols = lines
        .next()
        .unwrap()
        .split('\t')
        .map(String::from)
        .collect();
    (head.to_string(), cols, lines.count())
}
