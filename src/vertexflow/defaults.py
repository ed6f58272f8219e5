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
#: Hexagons (nx, ny) of the rhombile crystal cut three cells each (972 cells; supplement Sec. III.C).
RHOMBILE_SHAPE = (18, 18)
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
#: small-system ramp: Gaussian vertex kick (sqrt(A0)) at the start of every plateau; without
#: it a relaxed regular hexagon stays regular past beta_1 (docs/theory.md, "A kick")
SHAPE_RAMP_KICK = 1e-3
RAMP_KICK = 0.0  #: activity ramp of a sheet: no kick (Movie S1)
#: Small-system ramp from the command line: record every 10^4 steps (t = 100) and store a
#: frame every 10^5 (t = 1000), or the largest divisor of the plateau below these, unless
#: told otherwise: a plateau is 2e6 steps, and records every 100 steps would make a
#: single-cell ramp a 500 MB file that spends most of its time writing.
SHAPE_RAMP_RECORD_EVERY = 10_000
SHAPE_RAMP_FRAME_EVERY = 100_000


def activity_ramp_defaults(small_system: bool) -> dict:
    """The activity-ramp protocol a run gets for what it does not give: Movies S4-S5
    (0.1 to 0.5 by 0.004, t_relax = 20000, a kick) for a small system (an ``--init`` of a
    fixed number of cells: single, four, four-periodic), Movie S1 for a sheet."""
    if small_system:
        return {"beta_start": SHAPE_RAMP_BETA_START, "beta_end": SHAPE_RAMP_BETA_END,
                "dbeta": SHAPE_RAMP_DBETA, "t_relax": SHAPE_RAMP_T_RELAX,
                "kick": SHAPE_RAMP_KICK}
    return {"beta_start": RAMP_BETA_START, "beta_end": RAMP_BETA_END, "dbeta": RAMP_DBETA,
            "t_relax": RAMP_T_RELAX, "kick": RAMP_KICK}


def frame_every_for(record_every: int) -> int:
    """The default frame interval: the smallest multiple of ``record_every`` that is at
    least :data:`FRAME_STEPS` (1000 for the default record interval of 100)."""
    return -(-FRAME_STEPS // record_every) * record_every

# ---------------------------------------------------------------- sweeps (docs/sweeps.md)
SWEEP_WINDOW = 100.0     #: time at the end of a run over which a sweep averages observables
MAX_SWEEP_POINTS = 10**6  #: most points of one sweep (one file of results per point)
#: Classification of a point (Fig. 2f; docs/sweeps.md, "Phases"):
FLUID_K_T1 = 3e-4        #: fluid: steady-state k_T1 at least this (per cell per unit time) ...
SOLID_G_SIGMAS = 2.0     #: ... and G_xy (if measured) not this many standard errors above 0
RHOMBILE_Z = 3.05        #: rhombile solid: a solid whose mean coordination Z exceeds this
#: anisotropic solid: a solid (not rhombile) whose mean q exceeds the sweep's q at its
#: smallest beta (same other parameters; a Voronoi start has q = 0.19 at beta = 0) by this
ANISOTROPIC_DQ = 0.05
# ---------------------------------------------------------------- topological defects (supplement Sec. V)
DEFECT_SIGMA = 0.75     #: width sigma of the Gaussian coarse-graining kernel, in cell lengths
DEFECT_CUTOFF = 3.0     #: cut-off radius of the kernel, in units of sigma
DEFECT_SPACING = 0.5    #: spacing of the grid of the nematic field, in cell lengths
DEFECT_WINDOW = 10.0    #: side of the square window of the defect-centred maps, in cell lengths
DEFECT_MAP_POINTS = 41  #: nodes per side of the defect-centred maps
DEFECT_T1_WINDOW = 200.0  #: tau, the window of the T1 rate near defects (supplement Sec. V)
#: Most nodes of a nematic-field grid (a 1000-cell tissue at the default spacing has 4000).
DEFECT_MAX_GRID_NODES = 4 * 10**6
#: Largest kernel cut-off radius, in grid spacings (each cell adds to ~3 r^2 nodes).
DEFECT_MAX_KERNEL_RADIUS = 200
# ---------------------------------------------------------------- segmented images (tissues.labels)
LABELS_MAX_GAP = 2               #: zero-valued lines up to this many pixels wide are membranes
LABELS_BOUNDARY_TOLERANCE = 1.5  #: free-boundary polygons follow the pixels within this, pixels
LABELS_Z_THRESHOLD_PIXELS = 2.0  #: vertices closer than this many pixels form a cluster for Z
LABELS_T1_WINDOW_FRAMES = 10     #: window tau of k_T1 of a segmented movie, in frame intervals
TRACK_MIN_OVERLAP = 0.5          #: overlap tracking: shared pixels / the smaller cell's, at least
LABELS_T1_MIN_PIXELS = 2.0       #: a contact counts for T1s once its edge is this long, pixels
# Threads of one run
#: Tissues of at least this many cells step on several threads
#: (:mod:`vertexflow._kernels.parallel`); smaller ones stay on one, since sweeps
#: parallelise over their points.
PARALLEL_MIN_CELLS = 10_000
#: One-thread runs of at least this many cells switch, once it is compiled (on another
#: core, while they step), to the kernel that decides the T1 trials of the lengthening
#: and energy rules in a vectorized loop (:mod:`vertexflow.dynamics.background`): about
#: 15 % faster in the rhombile and fluid regimes at 1000 cells.
VECTORIZED_TRIALS_MIN_CELLS = 1000
#: Threads of a run of a large tissue; 0: all of numba's (``NUMBA_NUM_THREADS``, by
#: default the number of cores).
THREADS = 0
#: Tissues of at least this many cells have their half-edges and vertices renumbered
#: into an order that follows the cells, with twin half-edges side by side
#: (:mod:`vertexflow._kernels.order`) at every record step that is a
#: multiple of RENUMBER_EVERY (and at the start of a run at such a step).
RENUMBER_MIN_CELLS = 10_000
RENUMBER_EVERY = 10_000
