//! The slab-and-cap problem of issue 16 on one thread: for each layer element size, the total
//! force against the closed form and the median time of one warm evaluation (ms).
//!
//! Run: `cargo run --release -p arthro-contact --example slab_cap [-- --write-meshes DIR]`
//! (`--write-meshes` also writes the cap and the layers' top surfaces as OBJ files in mm, for
//! `crates/contact/scripts/opensim_peer.py`). Output: one tab-separated row per element size.

#[path = "../benches/common/slab_cap.rs"]
mod slab_cap;

use std::hint::black_box;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use arthro_geometry::TriMesh;

fn write_obj(mesh: &TriMesh, path: &Path) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    for v in mesh.vertices() {
        writeln!(out, "v {:.17e} {:.17e} {:.17e}", v.x, v.y, v.z)?;
    }
    for t in mesh.triangles() {
        writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    out.flush()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let meshes: Option<PathBuf> = match args.as_slice() {
        [] => None,
        [flag, dir] if flag == "--write-meshes" => Some(PathBuf::from(dir)),
        _ => return Err("usage: slab_cap [--write-meshes DIR]".into()),
    };
    if let Some(dir) = &meshes {
        std::fs::create_dir_all(dir)?;
        write_obj(&slab_cap::cap_mesh(), &dir.join("cap.obj"))?;
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let closed = slab_cap::closed_form_force();
    println!(
        "element_size_mm\telements\tcap_triangles\tactive\tforce_n\tclosed_form_n\tms_per_evaluation"
    );
    for h in slab_cap::ELEMENT_SIZES {
        if let Some(dir) = &meshes {
            write_obj(
                &slab_cap::layer_mesh(h),
                &dir.join(format!("layer_{h}.obj")),
            )?;
        }
        let model = slab_cap::model(h);
        let q = slab_cap::coordinates();
        // The same small state change as the OpenSim peer: si alternates by 1 nm.
        let mut q2 = q;
        q2.si += 1e-6;
        let poses = [q.to_pose(), q2.to_pose()];
        let (result, ms) = pool.install(|| {
            let mut cache = model.new_cache();
            let result = model.evaluate(&poses[0], &mut cache).unwrap();
            // Calibrate a batch of about 0.1 s, then take the median of 9 batches.
            let mut n = 1usize;
            loop {
                let t = Instant::now();
                for i in 0..n {
                    black_box(model.evaluate(&poses[i % 2], &mut cache).unwrap());
                }
                if t.elapsed() > Duration::from_millis(100) {
                    break;
                }
                n *= 2;
            }
            let mut batches: Vec<f64> = (0..9)
                .map(|_| {
                    let t = Instant::now();
                    for i in 0..n {
                        black_box(model.evaluate(&poses[i % 2], &mut cache).unwrap());
                    }
                    t.elapsed().as_secs_f64() * 1e3 / n as f64
                })
                .collect();
            batches.sort_by(f64::total_cmp);
            (result, batches[4])
        });
        println!(
            "{h}\t{}\t{}\t{}\t{:.3}\t{:.3}\t{:.4}",
            model.layer().len(),
            model.surface().len(),
            result.total.active_elements,
            result.total.axial_force(),
            closed,
            ms
        );
    }
    Ok(())
}
