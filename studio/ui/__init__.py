"""The browser studio: viser scene drawing, the landing page and its server glue.

``render`` draws a MuJoCo model and the learning overlays (demonstrations, GMM ellipsoids, GMR tube, trial
paths) in viser; ``app_shell`` starts the viser server and serves the landing page (``frontend_assets/``).
Neither holds session state: they draw what the session layer gives them.
"""
