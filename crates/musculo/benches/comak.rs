//! The COMAK solver on lenhart2015's walking settings (`data/lenhart2015/`): the settle step
//! with the first frame (1.21 s), and the settle step with the first two frames, so that the
//! difference is one warm-started frame. Files and model are read once and each problem (with
//! its contact meshes) is set up outside the timing.
//!
//! Run: `cargo bench -p arthro-musculo --bench comak`.

use std::hint::black_box;
use std::path::PathBuf;

use arthro_musculo::comak::{ComakInputs, ComakOptions, ComakProblem};
use arthro_musculo::comak_settings::ComakSettings;
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("data/lenhart2015/walking_comak_settings.xml");
    if !file.exists() {
        println!("skipped: {} is absent", file.display());
        return;
    }
    let mut settings = ComakSettings::read(&file).expect("settings");
    let inputs = ComakInputs::read(&settings).expect("inputs");
    let mut group = c.benchmark_group("comak");
    group.sample_size(10);
    for frames in [1usize, 2] {
        settings.stop_time = settings.start_time + (frames as f64 - 0.5) * 0.01;
        let options = ComakOptions::from_settings(&settings);
        group.bench_function(format!("settle + {frames} frame(s)"), |b| {
            b.iter_batched(
                || ComakProblem::new(&inputs, &settings, options.clone()).expect("problem"),
                |mut p| black_box(p.run(|_, _, _| {}).expect("run")),
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
