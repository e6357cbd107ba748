"""The paper's problem in NumPy alone: plant, controllers, noise, results, Pareto fronts,
feasible gains, the gain grid. Nothing here imports MuJoCo, matplotlib or files."""
