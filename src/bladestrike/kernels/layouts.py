"""Named fields of the packed arrays that the kernels take and fill.

The kernels take float64 arrays, not objects; each packed array's fields are named here,
once, and every kernel and every Python wrapper reads and writes them by these names.

Parameter arrays (built by the Python model layer, read by the kernels):

    model   (MODEL_SIZE,)       the rotating beam: hub speed, hub radius, length, and the
                                factor of the rigid impact-point speed (1 chordwise, 0
                                flapwise: the hub's rotation is normal to flapwise bending)
    profile (PROFILE_SIZE,)     a hub-speed profile: its code, a spin-up's final speed
                                and duration (its pieces: :mod:`.profile`)
    contact (CONTACT_SIZE,)     the contact model: spring stiffness
    pulse   (PULSE_SIZE,)       the pulse model: shape code, duration (0: from the
                                projectile's length), projectile density and aspect
    follow  (FOLLOW_SIZE,)      following a particle after its impacts (sequence kernel)
    impact  (IMPACT_SIZE,)      an impact model for the sequence kernel: its code, then
                                the contact and the pulse fields
    strikes (STRIKE_ROWS, N)    per strike: location, mass, restitution, particle velocity,
                                and (sequence kernel only) the arrival time

Result arrays (allocated by the Python wrappers, written by the kernels):

    out     (OUT_ROWS, N)         per strike or realization, rows OUT_* (the strike batch
                                  writes the first OUT_STRIKE_ROWS rows)
    per     (PER_ROWS, S)         per strike of a sequence, rows PER_*

Work arrays of the sequence kernel (one per range of realizations, for its P particles):

    particles (PARTICLE_ROWS, P)  per particle: its motion relative to the rigid motion of
                                  its impact point, how long it is followed, its contacts
    flags     (FLAG_ROWS, P)      per particle, bool: followed, spring still compressed
    modal     (MODAL_ROWS, n)     per mode: the modal state now, at the end of an impact
                                  phase and extended back (peak search); work vectors
    series    (SERIES_ROWS, n)    complex, per mode: the decay rates and the amplitudes of
                                  a particle's gap series

These few arrays carry what would otherwise be a dozen: every array a kernel call passes
costs two atomic reference-count updates, which add up on the per-event path.
"""

# model
MODEL_OMEGA = 0            # hub angular speed [rad/s]
MODEL_HUB_RADIUS = 1       # [m]
MODEL_LENGTH = 2           # [m]
MODEL_RIGID = 3            # rigid impact-point speed factor: 1 chordwise, 0 flapwise
MODEL_SIZE = 4

# profile (kernels.speed_profiles): a hub-speed profile's code and spin-up parameters
PROFILE_CODE = 0           # PROFILE_PIECEWISE or PROFILE_SPIN_UP
PROFILE_FINAL = 1          # final speed of a spin-up [rad/s]
PROFILE_DURATION = 2       # duration of a spin-up [s]
PROFILE_SIZE = 3
PROFILE_PIECEWISE = 0      # piecewise cubic polynomials only (ramp, table)
PROFILE_SPIN_UP = 1        # Kane-Ryan-Banerjee spin-up before the first piece

# contact
CONTACT_STIFFNESS = 0      # contact spring k_c [N/m]
CONTACT_SIZE = 1

# pulse
PULSE_SHAPE = 0            # PULSE_RECT or PULSE_HALF_SINE
PULSE_DURATION = 1         # [s]; 0: the projectile's length over the approach speed
PULSE_DENSITY = 2          # projectile density [kg/m^3]
PULSE_ASPECT = 3           # projectile length over diameter
PULSE_SIZE = 4
PULSE_RECT = 0
PULSE_HALF_SINE = 1

# follow
FOLLOW_ON = 0              # > 0: follow the particle (re-contacts, sticking)
FOLLOW_ANGLE = 1           # hub rotation [rad] for which it is followed
FOLLOW_MAX_CONTACTS = 2    # contacts of one particle followed
FOLLOW_SIZE = 3

# impact: an impact model's code followed by the contact and the pulse fields
IMPACT_CODE = 0            # CODE_RESTITUTION, CODE_CONTACT or CODE_PULSE
IMPACT_CONTACT_FIELDS = 1  # impact[IMPACT_CONTACT_FIELDS:][:CONTACT_SIZE] is a contact array
IMPACT_PULSE_FIELDS = 1 + CONTACT_SIZE   # ... and [IMPACT_PULSE_FIELDS:][:PULSE_SIZE] a pulse array
IMPACT_SIZE = 1 + CONTACT_SIZE + PULSE_SIZE
CODE_RESTITUTION = 0
CODE_CONTACT = 1
CODE_PULSE = 2

# strikes
STRIKE_LOCATION = 0        # impact location a [m]
STRIKE_MASS = 1            # particle mass m [kg]
STRIKE_RESTITUTION = 2     # coefficient of restitution e
STRIKE_VELOCITY = 3        # particle velocity v_m before impact [m/s]
STRIKE_ARRIVAL = 4         # arrival time in the realization's window [s] (sequences)
STRIKE_ROWS = 4
SEQUENCE_STRIKE_ROWS = 5

# out
OUT_BEAM_VELOCITY = 0      # impact-point velocity before impact [m/s]
OUT_PARTICLE_VELOCITY = 1  # particle velocity after impact [m/s]
OUT_IMPULSE = 2            # [N s]
OUT_ENERGY = 3             # vibration energy after impact [J]
OUT_MAX_TIP = 4            # max |tip deflection| [m]
OUT_TIME_TIP = 5           # its time [s] (since impact; sequences: since the window's start)
OUT_MAX_ROOT = 6           # max |root moment| [N m]
OUT_TIME_ROOT = 7          # its time [s]
OUT_CONTACT_DURATION = 8   # contact phase or pulse [s]
OUT_STRIKE_ROWS = 9
OUT_CONTACTS = 9           # contacts of the realization's particles (sequences)
OUT_STRIKES = 10           # strikes in the realization (sequences)
OUT_TRUNCATED = 11         # 1: a particle was dropped while it could still meet the beam
OUT_ROWS = 12
#: Rows of the maxima: (max, time) of output w = 0 (tip), 1 (root) at OUT_PEAKS + 2 w.
OUT_PEAKS = OUT_MAX_TIP

# per
PER_BEAM_VELOCITY = 0      # impact-point velocity at the strike's arrival [m/s]
PER_IMPULSE = 1            # total impulse of the strike's contacts [N s]
PER_PARTICLE_VELOCITY = 2  # after its last contact [m/s]
PER_CONTACTS = 3           # contacts of the strike's particle
PER_ROWS = 4

# particles
PARTICLE_Y = 0             # displacement y relative to the rigid motion of its point [m]
PARTICLE_VELOCITY = 1      # velocity ydot relative to it [m/s]
PARTICLE_INVERSE_MASS = 2  # inverse mass |p|^2 of the beam at its impact point [1/kg]
PARTICLE_LIMIT = 3         # end of the time it is followed [s]
PARTICLE_FIRST = 4         # approach speed of its first contact [m/s]; < 0 before it
PARTICLE_DASHPOT = 5       # contact dashpot over spring c / k_c of its last contact [s]
PARTICLE_RIGID = 6         # rigid speed of its point along the bending direction [m/s]
PARTICLE_CONTACTS = 7      # its contacts so far
PARTICLE_ROWS = 8

# flags
FLAG_ACTIVE = 0            # followed: it may meet the beam again
FLAG_OVERLAPPING = 1       # its last contact ended with the spring still compressed
FLAG_ROWS = 2

# modal
MODAL_STATE = 0            # rows MODAL_STATE, MODAL_STATE + 1: eta, eta' now
MODAL_AFTER = 2            # the same two rows at the end of an impact phase
MODAL_BACK = 4             # the same two rows extended back to 0 (the window's peak search)
MODAL_A = 6                # amplitude buffers a, b (kernels.free_response.amplitudes)
MODAL_B = 7
MODAL_PHI = 8              # eigenfunctions phi_k(a / L) at an arriving particle's point
MODAL_ROWS = 9

# series
SERIES_RATES = 0           # -sigma_k + i omega_k [1/s]
SERIES_GAP = 1             # amplitudes of the point's deflection p . eta(s) [m]
SERIES_RESUME = 2          # of the force criterion g + (c / k_c) g' of a resumed contact [m]
SERIES_OPENING = 3         # of the penetration -g [m]
SERIES_ROWS = 4
