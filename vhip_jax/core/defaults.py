"""Default model values, the paper's: one home for every command and function that has them."""

#: Gravitational acceleration of the paper's examples [m/s^2].
G = 9.8
#: Desired final CoM height of the paper's examples [m].
Z_FINAL = 1.0
#: Vmapped lanes per device of a sweep: the compile shape, measured for CPU devices
#: (a GPU needs thousands, see the README).
LANES_PER_DEVICE = 256
#: States per chunk of a sweep: the unit of work, of writing and of resuming.
CHUNK_SIZE = 16384
