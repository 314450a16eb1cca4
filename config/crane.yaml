# The paper's laboratory crane (section 5) and the controllers that run it.
# SI units throughout. Read by crane-brake, crane-learn, crane-scenario, and
# included by craned.yaml.
crane:
  trolley_mass_kg: 20.0   # M
  payload_mass_kg: 5.0    # m
  rope_length_m: 1.6      # l
  gravity_mps2: 9.8       # g
  period_s: 0.05          # T, control period
  theta_max_rad: 0.02     # swing limit
  force_max_n: 10.0       # |F| limit
  v_max_mps: 0.3          # trolley speed limit
