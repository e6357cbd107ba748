"""YAML experiment files: the schema (:mod:`.schema`), the run-folder store
(:mod:`.store`) and the resumable runner (:mod:`.runner`)."""
