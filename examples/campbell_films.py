"""Campbell diagram of the reference rotor on its linearised films, and the whirl onset.

    python examples/campbell_films.py [OUTPUT_DIR]

At each speed the rotor is put at its static equilibrium on the films, the films
are linearised there (8 stiffness and damping coefficients per bearing) and the
damped modes are computed; a mode with a negative log decrement is unstable (oil
whirl of the balanced rotor). Writes ``campbell.png``.
"""

import sys
from pathlib import Path

import numpy as np

import texstab

texstab.configure_process()

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
cfg = texstab.load_config()
speeds = np.linspace(50.0, 400.0, 8)  # rad/s
data = texstab.film_campbell(cfg, speeds, n_modes=4)

for speed, freqs, decs in zip(data.speeds, data.frequencies, data.log_dec, strict=True):
    lowest = min(range(len(decs)), key=lambda i: decs[i])
    print(f"{speed:6.1f} rad/s: whirl {freqs[lowest]:7.2f} rad/s, log dec {decs[lowest]:+.3f}")
for onset in data.critical_speeds:  # where the least stable log decrement changes sign
    print(f"whirl onset of the balanced rotor: {onset:.1f} rad/s")

fig = texstab.campbell_figure(data.speeds, data.frequencies, data.whirl, data.log_dec,
                              title="reference rotor on its films", critical=data.critical_speeds)
fig.savefig(out / "campbell.png", dpi=120)
print(f"wrote {out / 'campbell.png'}")
