"""The compiled tick's machinery: numba compilation (:mod:`.jit`), the parts' kept arrays
(:mod:`.packed`), the packed buffer's one layout and tick (:mod:`.tick`) and its kernels."""
