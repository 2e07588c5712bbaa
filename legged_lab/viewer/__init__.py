"""MuJoCo's interactive viewer on the env: steering a policy in play (interactive.py), watching training
(training.py), the window over a batched env (window.py) and the keys (controls.py)."""
