robot: go1
controllers: [proposed, convex]
modes: [standing, stepping]
duration: 3.5
push_directions: [forward, lateral]
push_impulses: [12.0, 16.0, 20.0, 25.0, 30.0]
payloads: []
frictions: []
noise_seeds: []
