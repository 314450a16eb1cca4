# The control core: physics, optimiser, controllers and the safe-distance logic.
# Pure computation: no threads, no sockets, no clocks; time is always passed in.
craned_add_subdirectories(
  model        # craned_model: parameters, plant, linear model
  qp           # craned_qp: dense active-set QP solver
  controllers  # craned_controllers: braking and nominal controllers
  safety       # craned_safety: safe distance, obstacle filter, supervisor (real time)
  safety_offline)  # craned_safety_offline: learning, braking runs, scenarios, model files
