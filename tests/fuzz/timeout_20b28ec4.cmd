tensile sim timeout_20b28ec4.cdn --duration 0.2 -o out  # timeout: seed 20261217 case 4419, from cdn/controllers/gyroscopic.cdn
