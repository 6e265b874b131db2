robot: table1
controllers: [proposed, convex]
modes: [trotting]
duration: 3.5
push_start: 1.575
push_directions: [forward, lateral]
push_impulses: [16.0, 20.0, 25.0, 30.0, 35.0]
payloads: []
frictions: []
noise_seeds: []
