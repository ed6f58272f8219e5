"""The paper's parameter values, in one place (docs/model.md, "Units and defaults").

The model, :class:`~vertexflow.config.RunConfig`, the command-line help and the README
all read these names; change a default here and nowhere else.  Units: lengths sqrt(A0),
time gamma/(K_A A0), stress K_A A0.
"""

# ---------------------------------------------------------------- the model (main text Eqs. 1-3)
K_A = 1.0        #: area modulus (sets the unit of stress)
A0 = 1.0         #: preferred area (sets the unit of area)
K_P = 0.02       #: perimeter modulus, K_A A0
P0 = 1.0         #: preferred perimeter, sqrt(A0)
BETA = 0.3       #: active stress amplitude, sigma_act = -beta Q (the rhombile regime)
SHAPE_TENSOR = "edge"   #: the shape tensor that drives the active stress (main text Eq. 3)

# ---------------------------------------------------------------- dynamics (supplement Sec. I.A)
GAMMA = 1.0      #: vertex friction (sets the unit of time)
DT = 0.01        #: time step, gamma/(K_A A0)
T1_THRESHOLD = 0.01      #: Delta_T1: edges shorter than this are T1 candidates
T1_NEW_LENGTH_FACTOR = 1.5   #: a flipped edge's length, in units of Delta_T1
#: The T1 rule of a run that names none (the choice is argued in docs/rhombile.md).
DEFAULT_T1_RULE = "lengthening"
#: Largest accepted dt K_A A0/gamma.  Explicit Euler inverts cells of a random Voronoi
#: tissue within a step for dt K_A A0/gamma >= 0.4 (measured at the default parameters,
#: beta = 0.3; a hexagonal tissue survives longer but with wrong dynamics); 0.1 leaves a
#: safety factor of 4 while allowing 10 times the paper's dt.
MAX_STABLE_DT = 0.1

# ---------------------------------------------------------------- initial tissue
N_CELLS = 1000   #: number of cells
NOISE = 0.01     #: standard deviation of the Gaussian vertex noise at t = 0, sqrt(A0)
PREPARE_TOL = 0.01        #: stress-free preparation: max |sigma_ab| reached (supplement Sec. I.B)
PREPARE_RELAX_TIME = 20.0  #: stress-free preparation: relaxation time per round

# ---------------------------------------------------------------- observables (supplement Sec. I.D)
T1_WINDOW = 100.0   #: tau, the window of the T1 rate k_T1 (Fig. 1)
Z_THRESHOLD = 0.01  #: vertices closer than this form a cluster for Z

# ---------------------------------------------------------------- a run
STEPS = 100_000     #: steps of a run (about the steady state, supplement Sec. I.A)
RECORD_EVERY = 100  #: observables are recorded every this many steps
#: Frames are stored about this often: the default frame interval is the smallest
#: multiple of the record interval that is at least this many steps.
FRAME_STEPS = 1000

# ---------------------------------------------------------------- limits (refused beyond, with the reason)
#: Most steps of one run: 10^9 steps of 1000 cells take about a day on one core
#: (continue a longer run with --resume and a larger --steps).
MAX_STEPS = 10**9
#: Most cells of a tissue (a million cells need about 1 GB and a second a step).
MAX_CELLS = 10**6
#: Most points of a shear ramp or betas of an activity ramp (one record and frame each).
MAX_PROTOCOL_POINTS = 10**5
#: Largest Lees-Edwards strain |gamma_xy| of a box (beyond it the image shifts
#: strain * Ly lose the precision of the positions).
MAX_STRAIN = 1000.0
#: Seeds are stored as 64-bit integers.
MAX_SEED = 2**63 - 1

# ---------------------------------------------------------------- protocols
SHEAR_STRAIN = 0.01       #: step strain of `shear step` (supplement Sec. I.C.2)
SHEAR_RELAX = 100.0       #: relaxation after a strain step
SHEAR_WINDOW = 100.0      #: averaging window of `shear step`
SHEAR_STRAIN_STEP = 0.01  #: strain increment of `shear ramp` (supplement Sec. I.C.3)
SHEAR_MAX_STRAIN = 3.0    #: total strain of `shear ramp`
RAMP_BETA_START = 0.17    #: activity ramp of Movie S1: first beta
RAMP_BETA_END = 0.5       #: activity ramp: last beta
RAMP_DBETA = 0.003        #: activity ramp: beta increment
RAMP_T_RELAX = 1000.0     #: activity ramp: relaxation time after each increment
SHAPE_RAMP_BETA_START = 0.1   #: activity ramp of the small systems (Movies S4-S5): first beta
SHAPE_RAMP_BETA_END = 0.5     #: small-system ramp: last beta
SHAPE_RAMP_DBETA = 0.004      #: small-system ramp: beta increment
SHAPE_RAMP_T_RELAX = 20000.0  #: small-system ramp: relaxation time after each increment


def frame_every_for(record_every: int) -> int:
    """The default frame interval: the smallest multiple of ``record_every`` that is at
    least :data:`FRAME_STEPS` (1000 for the default record interval of 100)."""
    return -(-FRAME_STEPS // record_every) * record_every

# Threads of one run
#: Tissues of at least this many cells step on several threads
#: (:mod:`vertexflow._kernels.parallel`); smaller ones stay on one, since sweeps
#: parallelise over their points.
PARALLEL_MIN_CELLS = 10_000
#: Threads of a run of a large tissue; 0: all of numba's (``NUMBA_NUM_THREADS``, by
#: default the number of cores).
THREADS = 0
#: Tissues of at least this many cells have their half-edges and vertices renumbered
#: into cell order (:mod:`vertexflow._kernels.order`) at every record step that is a
#: multiple of RENUMBER_EVERY (and at the start of a run at such a step).
RENUMBER_MIN_CELLS = 10_000
RENUMBER_EVERY = 10_000
