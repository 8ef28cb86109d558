"""The arthro Python module in one page: filter a measured signal, evaluate the contact of an
implant at a pose, and simulate a loaded flexion under LDCS control.

    pip install ./python        # from the repository root (builds the Rust crates with maturin)
    python docs/python_example.py

Units (docs/conventions.md): Hz; degrees and mm for poses; N, N*m, MPa for loads and pressures;
the tibial implant frame of a right knee (+x lateral, +y anterior, +z superior).
"""

import numpy as np

import arthro

# 1. Signal: the same numbers as scipy.signal, without scipy.
fs = 100.0  # Hz
t = np.arange(0.0, 2.0, 1.0 / fs)
noise = 0.1 * np.sin(2 * np.pi * 20.0 * t)
force = -1000.0 - 300.0 * np.sin(2 * np.pi * t) + 50.0 * noise  # N, compression negative
sos = arthro.butter(4, 6.0, fs)  # (2, 6) second-order sections, 6 Hz low-pass
smooth = arthro.sosfiltfilt(sos, force)  # zero phase: -3 dB at 5.39 Hz for this design
f, pxx = arthro.welch(force - force.mean(), fs, nperseg=100)
print(f"20 Hz noise: {pxx[f == 20.0][0]:.3g} N^2/Hz before filtering, "
      f"{arthro.welch(smooth - smooth.mean(), fs, nperseg=100)[1][f == 20.0][0]:.3g} after")

# 2. Contact: the parametric ultra-congruent implant on a Fregly 2008 UHMWPE layer.
model = arthro.ContactModel.from_preset("ultra-congruent", law="fregly", element_size=1.0)
r = model.evaluate({"fe": 10.0, "si": 36.9})  # deg, mm; omitted keys are 0
print(f"{model}\n  {r}")
print(f"  force {np.round(r.force_N, 2)} N, CoP {np.round(r.cop_mm, 2)} mm, "
      f"medial {r.medial.axial_force_N:.1f} N, lateral {r.lateral.axial_force_N:.1f} N")
# per-element pressure with the element centroids: a pressure map to plot (e.g. plt.tricontourf)
hot = np.argmax(r.pressure_MPa)
print(f"  peak {r.pressure_MPa[hot]:.2f} MPa at {np.round(model.element_centroids_mm[hot], 1)} mm")

# 3. Simulation: a loaded flexion (a dict of columns, or a canonical CSV path, or a DataFrame).
n = 11
trial = {
    "time_s": np.linspace(0.0, 0.1, n),
    "fe_deg": np.linspace(0.0, 30.0, n),
    "aa_deg": np.zeros(n), "ie_deg": np.linspace(0.0, 3.0, n),
    "ml_mm": np.zeros(n), "ap_mm": np.linspace(0.0, -1.0, n), "si_mm": np.full(n, 37.2),
    "force_ml_N": np.zeros(n), "force_ap_N": np.full(n, -10.0),
    "force_si_N": -1000.0 - 200.0 * np.sin(np.linspace(0.0, np.pi, n)),
    "moment_fe_Nm": np.zeros(n), "moment_aa_Nm": np.full(n, 1.0), "moment_ie_Nm": np.zeros(n),
}
out = arthro.simulate(model, trial, "ldcs", as_frame=False)  # as_frame=None: pandas if installed
assert np.all(out["status"] == 0), "every frame converged"
for k in range(0, n, 5):
    print(f"  fe {out['fe_deg'][k]:5.1f} deg: ap {out['ap_mm'][k]:6.3f} mm, "
          f"ie {out['ie_deg'][k]:6.3f} deg, peak {out['peak_pressure_MPa'][k]:.2f} MPa")
