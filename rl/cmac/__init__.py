"""CMAC approximators (Albus 1975) and the rules that fit them.

    cmac = CMAC(CMACConfig(lower=(-1, -1), upper=(1, 1), resolution=(8, 8)))
    cmac.predict(x)                      # Σ_k w[φ_k(x)] / P for inputs x (B, ..., d)
    cmac.update(x, targets, 0.1)         # the LMS rule on the storage elements φ_k(x)

The modules, in reading order:
  core             the tile coder's idea on a page: scale, offset, quantize, hash,
                   predict, update (`CMAC`, `CMACConfig`, `hash_keys`);
  kernels          its compiled loops (numba) and the named tuples they take, the
                   `AddressTable` first;
  checks           the checks of `CMACConfig`'s fields and `CMAC`'s arguments;
  files            reading a CMAC bundle back (`CMAC.load`, `MultiresolutionCMAC.load`);
  multiresolution  Moody's coarse-to-fine stack of CMACs (`MultiresolutionCMAC`);
  lms              Widrow & Hoff's least-mean-square rule as pure functions;
  td               TD(0) value learning of a fixed policy, tabular or on a CMAC.
"""

from rl.cmac.core import OFFSETS, CMAC, CMACConfig, hash_keys
from rl.cmac.checks import check_size

__all__ = ["CMAC", "OFFSETS", "CMACConfig", "check_size", "hash_keys"]
