"""Drive a run from Python: the silo, 1000 steps, then the state digest, the same hex string
`grains run --scene silo --steps 1000` prints. Usage: python silo_digest.py [STEPS]"""

import sys

import grains

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
scene = grains.Scene.builtin("silo")
sim = grains.Simulation(scene)
sim.step(steps)  # the GIL is released while the engine steps
pos, vel = sim.positions(), sim.velocities()  # (N, 2) numpy arrays, mobile grains first
mobile = slice(0, sim.n_mobile)
print("step %d, time %.4f (dt %.3e), %d grains, %d discharged"
      % (sim.step_number, sim.time, sim.dt, sim.n_mobile, sim.discharged), file=sys.stderr)
print("mean height %.3f d, mean v_y %.4f sqrt(g d)"
      % (pos[mobile, 1].mean(), vel[mobile, 1].mean()), file=sys.stderr)
print(sim.digest())
