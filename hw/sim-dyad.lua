-- The built-in simulated dyad: what `exodyad run` and `exodyad check` use when no --hw is given.
-- Two simulated X2s (src/sim) on in-process buses, worn by the paper's users A and B
-- (Kucuktabak et al., ICORR 2023), walking on treadmills at 0.8 km/h. Every key left out keeps
-- the engine's default (exodyad-hw(5) lists them), so this file configures exactly
-- engine::simulated_dyad_defaults(); tests/hardware holds it to that.
return {
  name = "sim-dyad",
  description = "the built-in simulated dyad: the paper's users A and B in two simulated X2s",
  simulated = true,
  rate_hz = 333,  -- the paper's 3 ms loop
  simulator = {
    seed = 1,  -- same seed, same session (exodyad run --seed N replaces it)
    A = { user = "users/paper-a.lua" },  -- the larger range of motion, longer strides
    B = { user = "users/paper-b.lua", initial_phase = 0.3 },  -- starts a third of a cycle later
  },
}
