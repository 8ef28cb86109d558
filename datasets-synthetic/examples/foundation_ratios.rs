//! The truth foundation against the analysis model's on the unworn ultra-congruent dish, as
//! the CalculiX comparison of `../shared/papers.md` measures FE against EF: the femur at the
//! nominal pose pressed straight down under 1000 N and 2000 N (SI under load, every other DOF
//! held), indentation from first touch and peak pressure.
//!
//! `cargo run --release -p datasets-synthetic --example foundation_ratios [SCALE COMPLIANCE]`
//! prints, for a pressure scale of the Fregly law and a support compliance (mm/N), the
//! truth / analysis ratios (CalculiX: indentation 1.67 / 1.82, peak pressure 0.72 / 0.78).

use datasets_synthetic::truth::foundation_at_load;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (scale, compliance) = match args.as_slice() {
        [s, c] => (*s, *c),
        _ => (
            datasets_synthetic::truth::FOUNDATION_PRESSURE_SCALE,
            datasets_synthetic::truth::SUPPORT_COMPLIANCE_MM_PER_N,
        ),
    };
    for load in [1000.0, 2000.0] {
        let (d_ef, p_ef) = foundation_at_load(1.0, 0.0, load).expect("analysis model solves");
        let (d, p) = foundation_at_load(scale, compliance, load).expect("truth solves");
        println!(
            "{load} N: analysis {d_ef:.4} mm {p_ef:.2} MPa; truth {d:.4} mm {p:.2} MPa; ratios indentation {:.3} peak {:.3}",
            d / d_ef,
            p / p_ef
        );
    }
}
