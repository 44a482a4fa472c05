"""studylib: shared helpers for the five reproduced studies of neural-network robot dynamics.

Modules by concept (one guess finds a piece):

- ``sim``           PyBullet session (DIRECT), recording, snapshots
- ``plants``        one module per simulated plant; every plant returns a :class:`plants.Dataset`
- ``trajectories``  reference signals (smooth random functions, cubic segments, Gaussian targets, square waves)
- ``signals``       differentiation, filtering, downsampling
- ``metrics``       MAE, RMSE, NRMSE, accuracy (batoid eq. 9), DTW percentage error (batoid eq. 12)
- ``trainer``       the one training loop for torch models, and seeding
- ``learners``      fit/predict learners (torch MLP, Levenberg-Marquardt MLP, RBF network)
- ``cache``         content-addressed data cache under ``data/``
- ``results``       the results contract (results.json), figures, tables, scorecards
- ``studies``       one module per study: its parameters, profiles and study-specific logic
- ``runner``/``cli`` papermill execution of the notebooks (``studylib run``)
"""

__version__ = "0.1.0"
