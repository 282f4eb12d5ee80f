tensile view uncoded_ac08b954  # uncoded: seed 20261217 case 269, from (sim output)/summary.json
