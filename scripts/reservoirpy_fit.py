"""ReservoirPy's fit on a `recna collect` CSV, for scripts/compare-reservoirpy.sh.

The same work as `recna train --reservoir N`: a dense N(0, 1) W scaled to
spectral radius 0.9, inputs and bias +-0.2 on 20 % of the weights (the
behaviour column too: ReservoirPy has no per-column setting), no leak, the
state from 0 at each recorded stage, and a ridge readout of [1, u, x] on the
turn / 15 deg. Prints the times of reading the CSV, building the reservoir
(W and its spectral radius) and the fit, in seconds, and the training NMSE;
with --json, one JSON object of the same figures and the versions instead.
"""

import json
import sys
import time

t0 = time.perf_counter()
import numpy as np  # noqa: E402
import reservoirpy as rpy  # noqa: E402
import scipy  # noqa: E402
from reservoirpy.nodes import Reservoir, Ridge  # noqa: E402

t_import = time.perf_counter() - t0
args = [a for a in sys.argv[1:] if a != "--json"]
as_json = len(args) < len(sys.argv) - 1
path, units = args[0], int(args[1])
rng = np.random.default_rng(1)

t0 = time.perf_counter()
data = np.loadtxt(path, delimiter=",", skiprows=1)
t_read = time.perf_counter() - t0
behavior = data[:, 1]
u = data[:, 2:36]
u = np.hstack([u, behavior[:, None]])  # 17 distances, 17 colours, behaviour
y = data[:, 36:37] / 15.0
stages = [np.flatnonzero(behavior == b) for b in (0.0, 1.0)]
xs = [u[i] for i in stages]
ys = [y[i] for i in stages]

t0 = time.perf_counter()
bias = 0.2 * rng.choice([-1.0, 0.0, 1.0], size=units, p=[0.1, 0.8, 0.1])
reservoir = Reservoir(
    units,
    sr=0.9,
    lr=1.0,
    input_scaling=0.2,
    input_connectivity=0.2,
    rc_connectivity=1.0,
    bias=bias,
    seed=1,
)
readout = Ridge(ridge=1e-2, fit_bias=True)
esn = reservoir >> readout
reservoir.initialize(xs[0])
t_build = time.perf_counter() - t0

t0 = time.perf_counter()
esn.fit(xs, ys, warmup=0)
t_fit = time.perf_counter() - t0

pred = []
for x in xs:
    reservoir.reset()
    pred.append(esn.run(x))
pred = np.vstack(pred)
target = np.vstack(ys)
nmse = float(np.mean((pred - target) ** 2) / np.var(target))
if as_json:
    blas = np.__config__.CONFIG["Build Dependencies"]["blas"]
    print(json.dumps({
        "reservoirpy": rpy.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "blas": f"{blas.get('name')} {blas.get('version')}",
        "python": sys.version.split()[0],
        "import_seconds": t_import,
        "read_seconds": t_read,
        "build_seconds": t_build,
        "fit_seconds": t_fit,
        "total_seconds": t_read + t_build + t_fit,
        "samples": int(len(data)),
        "nmse": nmse if np.isfinite(nmse) else None,
    }, allow_nan=False))
else:
    print(f"reservoirpy {rpy.__version__}: import {t_import:.3f} s, read CSV {t_read:.3f} s, "
          f"build {t_build:.3f} s, fit {t_fit:.3f} s, total {t_read + t_build + t_fit:.3f} s; NMSE {nmse:.4f}")
