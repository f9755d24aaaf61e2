"""The model's default subject and its specimen's mass: constants only, so that ``tlem --help`` can print them
without importing Pinocchio or SciPy (:mod:`tlem.model.skeleton` and :mod:`tlem.model.scaling` re-export them)."""

from __future__ import annotations

# The generic model's subject where none is given (``tlem info``, ``view``, ``strength`` without a scaled model).
DEFAULT_MASS_KG = 75.0
DEFAULT_HEIGHT_M = 1.75

# Body mass of the dissected TLEM 2.0 specimen, used for the muscle mass and PCSA ratios. TLEM 2.0 does
# not state it; the 105 kg of the thesis belong to TLEM 1.0's specimen (thesis ch. 2), another person.
# It is estimated from TLEM 2.0's own inertial table (Table A1, the specimen's segment masses): femur
# 5.9888, tibia 2.2647, talus 0.045582 and foot 0.65808 kg make one leg 8.957 kg, which is 18.26 % of
# body mass in Dumas et al. 2007 (male: thigh 12.3 + leg 4.8 + foot 1.2 of 100.2 %), hence 49.0 kg.
# (The 105 kg specimen with this leg would have legs of 8.5 % of its mass, half the usual.) It is a
# setting (``specimen_mass``), written into every scaled model.
SPECIMEN_LEG_MASS_KG = 5.9888 + 2.2647 + 0.045582 + 0.65808  # TLEM 2.0 Table A1
DUMAS_2007_MALE_LEG_FRACTION = (12.3 + 4.8 + 1.2) / 100.2
SPECIMEN_MASS_KG = round(SPECIMEN_LEG_MASS_KG / DUMAS_2007_MALE_LEG_FRACTION, 1)

#: Every joint whose contact force a run computes, in the order of the tables and files (``<joint>_<side>``): the
#: one list of them (the contact-force stage, plausibility checks, cycle tables, cohort plots use it).
CONTACT_JOINTS = ("hip", "knee", "ankle", "patellofemoral")

# The isometric strength curves' specific tension (N/cm²), thesis ch. 4.2.2 (tlem.analyses.strength).
DEFAULT_STRENGTH_SIGMA_N_CM2 = 27.0
