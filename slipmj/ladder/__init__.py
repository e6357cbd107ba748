"""The realism ladder (docs/ladder.md): rungs of increasing physical realism in
MuJoCo, each a scene with its gripper settings (:mod:`.rungs`), the paper's claims
rechecked on each (:mod:`.claims`), the step cost of each (:mod:`.bench`)."""
