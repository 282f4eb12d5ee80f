tensile view uncoded_b3895e6b  # uncoded: seed 20261217 case 128, from (sim output)/scene.json
