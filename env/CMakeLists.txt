# env: the simulated world (Box2D), scenarios, behaviour models, the gym-style Env.
