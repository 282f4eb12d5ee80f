tensile sim --passive --terrain random:3 -p terrain.size=0.1 --duration 1 -o out  # panic: fixed (parry3d heightfield of 1 x 1 samples; now E505)
