//! One warm contact evaluation of the slab-and-cap problem of issue 16 (see
//! `common/slab_cap.rs`) at layer element sizes 0.5, 0.25 and 0.1 mm (3 200, 12 800, 80 000
//! elements), on a one-thread rayon pool. The OpenSim peer is
//! `crates/contact/scripts/opensim_peer.py`.
//!
//! Run: `cargo bench -p arthro-contact --bench slab_cap`

mod common;

use std::hint::black_box;

use common::slab_cap;
use criterion::{Criterion, criterion_group, criterion_main};

fn benches(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for h in slab_cap::ELEMENT_SIZES {
        let model = slab_cap::model(h);
        let pose = slab_cap::coordinates().to_pose();
        let mut cache = model.new_cache();
        let r = model.evaluate(&pose, &mut cache).unwrap();
        println!(
            "slab_cap {h} mm: {} elements, {} active, {:.2} N (closed form {:.2} N)",
            model.layer().len(),
            r.total.active_elements,
            r.total.axial_force(),
            slab_cap::closed_form_force()
        );
        c.bench_function(
            &format!("slab_cap/{}_elements/one_thread", model.layer().len()),
            |b| {
                pool.install(|| {
                    b.iter(|| black_box(model.evaluate(black_box(&pose), &mut cache).unwrap()))
                })
            },
        );
    }
}

criterion_group! {
    name = slab;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = benches
}
criterion_main!(slab);
