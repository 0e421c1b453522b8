"""The paper's constants, in SI units (m, m/s, rad, s).

Ye, Yung & Wang (2003) give most values in centimetres; every module of the project takes
them from here so that a unit slip cannot hide in a literal.  Names follow the paper.
"""

from __future__ import annotations

import math

#: Robot radius R_v (Table II: 20 cm).
ROBOT_RADIUS = 0.20
#: Sonar range limits l_min, l_max (§V-A: effective range 10-210 cm).
L_MIN = 0.10
L_MAX = 2.10
#: Group distance bounds d_min = R_v + l_min, d_max = R_v + l_max (§II-C).
D_MIN = ROBOT_RADIUS + L_MIN
D_MAX = ROBOT_RADIUS + L_MAX
#: Breakpoint bounds x_min = d_min, x_max (Table II: 30 cm and 220 cm).
X_MIN = 0.30
X_MAX = 2.20
#: Time between two decisions, ΔT (§V-A: 0.3 s).
TIME_STEP = 0.3
#: Steering per step y2 in [y2_min, y2_max] (±30°, i.e. 100°/s at ΔT = 0.3 s).
Y2_MIN = -math.radians(30.0)
Y2_MAX = math.radians(30.0)
#: Speed during the supervised phase and the initial speed centre b_1 (15 cm/s).
SUPERVISED_SPEED = 0.15

#: The sonar ring: 24 sonars with a 15° cone each; sonar k points at (8 - k)·15°.
SONAR_COUNT = 24
SONAR_FOV = math.radians(15.0)
#: Five front groups of three sonars each feed the fuzzy system (eq. 1).
GROUP_COUNT = 5
#: Fuzzy sets per input (VN, NR, FR) and the resulting number of rules (3**5).
LABELS = ("VN", "NR", "FR")
RULE_COUNT = len(LABELS) ** GROUP_COUNT
#: Breakpoints per input, x_1i ... x_7i (eq. 2).
BREAKPOINT_COUNT = 7

#: Supervised convergence criterion on J (§V-A: ≈ 0.1° of output error).
J_CONVERGED = 1.389e-6
#: At most this many descent iterations per training pair in the on-line scheme (§V-A).
ONLINE_MAX_ITERATIONS = 20

#: The universe of the output centres a rule base may hold: speed b_1j in m/s (the
#: simulator's top speed), steering b_2j in rad per step (twice the ±30° of one step, so a
#: learner may push a rule beyond the steering clip without leaving the file format).
SPEED_BOUNDS = (0.0, 0.5)
STEER_BOUNDS = (-math.pi / 3, math.pi / 3)
