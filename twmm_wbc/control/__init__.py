"""The controller and its parts: balance, arm tasks, pitch models, observers, estimators, the
measurement guard, the base loops (velocity, yaw, lateral margin, traction), the registries."""
