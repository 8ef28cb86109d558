"""Reference gaps of the CAMS-Knee Innex components at OpenSim-JAM's seat, for tests/tka.rs.

Independent of arthro's code: numpy reads the two binary STL files, the seat comes from the
default coordinates of `knee_r` in `cams_Mplus_right_contact.osim` (its translations along the
component's x, y, z; its rotations must be zero), and scipy's cKDTree finds the nearest femoral
triangle centroid of every inlay vertex. The signed distance is the vertex's height above that
triangle's plane along its winding normal (the femoral surface's outward normal), as
`arthro_musculo::tka::TkaGaps` defines it; per side (inlay x < 0 medial, x > 0 lateral) the
smallest one and the inlay vertex where it occurs (mm, inlay frame).

Run from this folder: python3 tka_gap_reference.py  (numpy, scipy) -> ../reference/tka_cams_seat_gaps.csv
"""

import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

HERE = Path(__file__).resolve().parent
DATA = HERE.parent / "data" / "cams-innex"


def read_binary_stl(path):
    b = path.read_bytes()
    n = struct.unpack("<I", b[80:84])[0]
    assert 84 + 50 * n == len(b), f"{path} is not binary STL"
    rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    return np.frombuffer(b[84:], dtype=rec, count=n)["v"].astype(float) * 1000.0  # m -> mm


def seat_mm():
    root = ET.parse(DATA / "cams_Mplus_right_contact.osim").getroot()
    joint = next(j for j in root.iter("CustomJoint") if j.get("name") == "knee_r")
    q = {c.get("name"): float(c.findtext("default_value")) for c in joint.iter("Coordinate")}
    for r in ("knee_flex_r", "knee_add_r", "knee_rot_r"):
        assert q[r] == 0.0, r
    return np.array([q["knee_lat_r"], q["knee_ant_r"], q["knee_sup_r"]]) * 1000.0


def main():
    femur = read_binary_stl(DATA / "femur_implant_Mplus_JWI_contact.stl")
    inlay = read_binary_stl(DATA / "tibia_inlay_JWI_contact.stl")
    n = np.cross(femur[:, 1] - femur[:, 0], femur[:, 2] - femur[:, 0])
    keep = np.linalg.norm(n, axis=1) > 0
    femur, n = femur[keep], n[keep]
    n /= np.linalg.norm(n, axis=1)[:, None]
    c = femur.mean(axis=1)
    # Inlay vertices (unique) in the femoral component frame at the seat.
    v = np.unique(inlay.reshape(-1, 3), axis=0)
    p = v + seat_mm()
    _, i = cKDTree(c).query(p)
    gap = np.einsum("ij,ij->i", p - c[i], n[i])
    rows = ["side,gap_mm,x_mm,y_mm,z_mm"]
    for name, sign in (("medial", -1.0), ("lateral", 1.0)):
        side = np.where(sign * v[:, 0] > 0, gap, np.inf)
        k = int(np.argmin(side))
        rows.append(f"{name},{gap[k]:.9f},{v[k, 0]:.6f},{v[k, 1]:.6f},{v[k, 2]:.6f}")
    out = HERE.parent / "reference" / "tka_cams_seat_gaps.csv"
    out.write_text("\n".join(rows) + "\n")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
