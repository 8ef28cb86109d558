//! STL load speed on the real CAMS-Knee femur (binary, metres, 28 532 triangles), or, where the
//! shared data is absent, on the generated ultra-congruent femur written to a temporary file.
//! Also the time to build the parametric implants at their default element sizes.
//!
//! Run: `cargo bench -p arthro-geometry --bench stl`. Criterion prints MiB/s for `read_file`
//! (file read plus parse, weld, defect screening) and elements/s (triangles/s) for
//! `parse_memory`.

use std::path::PathBuf;

use arthro_geometry::implant::{Implant, ImplantPreset};
use arthro_geometry::stl::parse_stl;
use arthro_geometry::{LengthUnit, StlOptions, read_stl, write_stl_to};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn input() -> (PathBuf, LengthUnit, Option<tempfile::TempDir>) {
    let real = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/implants/cams-innex/femur_implant_Mplus_JWI_contact.stl");
    if real.exists() {
        return (real, LengthUnit::Metre, None);
    }
    println!(
        "{} is absent: benchmarking the generated UC femur",
        real.display()
    );
    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = dir.path().join("femur.stl");
    let imp = Implant::preset(ImplantPreset::UltraCongruent).expect("the preset builds");
    let mut bytes = Vec::new();
    write_stl_to(&mut bytes, imp.femur(), LengthUnit::Millimetre).expect("the mesh is written");
    std::fs::write(&path, bytes).expect("the temporary file is written");
    (path, LengthUnit::Millimetre, Some(dir))
}

fn bench_stl(c: &mut Criterion) {
    let (path, unit, _keep) = input();
    let options = StlOptions::new(unit);
    let bytes = std::fs::read(&path).expect("the STL file reads");
    let (_, report) = parse_stl(&bytes, &options).expect("the STL file parses");
    println!(
        "{}: {} bytes, {} triangles",
        path.display(),
        bytes.len(),
        report.triangles_in_file
    );
    let mut g = c.benchmark_group("stl_load");
    g.sample_size(30);
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("read_file", |b| {
        b.iter(|| read_stl(&path, &options).expect("reads"))
    });
    g.throughput(Throughput::Elements(report.triangles_in_file as u64));
    g.bench_function("parse_memory", |b| {
        b.iter(|| parse_stl(&bytes, &options).expect("parses"))
    });
    g.finish();
}

fn bench_implant(c: &mut Criterion) {
    let mut g = c.benchmark_group("implant_build");
    g.sample_size(10);
    for p in ImplantPreset::ALL {
        g.bench_function(p.name(), |b| b.iter(|| Implant::preset(p).expect("builds")));
    }
    g.finish();
}

criterion_group!(benches, bench_stl, bench_implant);
criterion_main!(benches);
