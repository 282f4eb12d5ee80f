tensile sweep stack-overflow_8c421d3a.toml --jobs 1 --shard 1/1000 -o out  # stack-overflow: seed 777 case 7084, from tests/ui_study/objective_unknown_field.toml
