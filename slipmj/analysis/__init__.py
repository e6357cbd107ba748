"""What is computed from runs of both models: the cross-validation of MuJoCo against the
1-D model (:mod:`.crossval`), the HTML report of run folders (:mod:`.report`), and the
speed figures (:mod:`.bench`)."""
