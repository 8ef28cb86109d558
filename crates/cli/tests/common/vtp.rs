//! A reader of the `.vtp` files arthro writes, on an XML parser of its own (roxmltree), so that
//! the tests check the files and not arthro's writer against itself.

use std::path::Path;

use arthro_contact::nalgebra::Vector3;

/// One piece of a `.vtp` file, parsed with an XML parser of its own (not arthro's writer).
pub struct VtpPiece {
    pub points: Vec<[f64; 3]>,
    pub triangles: Vec<[usize; 3]>,
    pub cells: std::collections::BTreeMap<String, Vec<f64>>,
}

fn numbers(node: roxmltree::Node) -> Vec<f64> {
    node.text()
        .unwrap_or("")
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect()
}

pub fn read_vtp(path: &Path) -> VtpPiece {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let root = doc.root_element();
    assert_eq!(root.attribute("type"), Some("PolyData"));
    let piece = root
        .descendants()
        .find(|n| n.has_tag_name("Piece"))
        .unwrap();
    let n_points: usize = piece.attribute("NumberOfPoints").unwrap().parse().unwrap();
    let n_polys: usize = piece.attribute("NumberOfPolys").unwrap().parse().unwrap();
    let array = |parent: &str, name: Option<&str>| {
        let p = piece.children().find(|n| n.has_tag_name(parent)).unwrap();
        let a = p
            .children()
            .find(|n| {
                n.has_tag_name("DataArray") && (name.is_none() || n.attribute("Name") == name)
            })
            .unwrap();
        numbers(a)
    };
    let xyz = array("Points", None);
    assert_eq!(xyz.len(), 3 * n_points);
    let conn = array("Polys", Some("connectivity"));
    let offsets = array("Polys", Some("offsets"));
    assert_eq!(offsets.len(), n_polys);
    for (t, o) in offsets.iter().enumerate() {
        assert_eq!(*o as usize, 3 * (t + 1), "every polygon is a triangle");
    }
    let cells = piece
        .children()
        .find(|n| n.has_tag_name("CellData"))
        .unwrap()
        .children()
        .filter(|n| n.has_tag_name("DataArray"))
        .map(|a| {
            let v = numbers(a);
            assert_eq!(v.len(), n_polys);
            (a.attribute("Name").unwrap().to_owned(), v)
        })
        .collect();
    VtpPiece {
        points: xyz.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
        triangles: conn
            .chunks(3)
            .map(|c| [c[0] as usize, c[1] as usize, c[2] as usize])
            .collect(),
        cells,
    }
}

pub fn sub(a: [f64; 3], b: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0] - b[0], a[1] - b[1], a[2] - b[2])
}
