"""The layout of the film's state and Jacobian band, shared by every kernel.

State: ``z = [w_0, m_0, w_1, m_1, ..., m_{n-2}, w_{n-1}]`` (cell volumes in V0 and solute
masses, interleaved so that the Jacobian is banded with KL = 5 sub- and KU = 4
super-diagonals), then R, V, E, D. The band of the z block is stored as
``band[KU + i - j, j] = df_i/dz_j``.

numba compiles these numbers into the kernels, and its cache checks only the file of
each kernel: after a change here, clear the cache (touch the kernel modules).
"""

KL = 5
KU = 4
BAND_ROWS = KL + KU + 1
