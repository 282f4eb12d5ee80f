#!/usr/bin/env python3
"""Regenerates the bad model files of this directory from models/icosahedron.toml: each is a
copy with one defect. Run from the crate root, then TENSILE_BLESS=1 cargo test --release
robot::bad_model_files and review the *.stderr goldens by eye. (The *.args cases name a model
and command-line overrides instead.)"""
base = open('models/icosahedron.toml').read()

def mk(name, old, new):
    assert old in base, (name, old)
    open(f'tests/ui_model/{name}.toml', 'w').write(base.replace(old, new, 1))

mk('unknown_key', 'damping = 1.0               # N·s/m', 'dampng = 1.0                # N·s/m')
mk('bad_node_index', '[3, 6], [3, 7], [3, 9], [3, 11],', '[3, 6], [3, 7], [3, 9], [3, 12],')
mk('negative_mass', 'mass = 1.0                  # kg, thesis table 5.3', 'mass = -1.0                 # kg, thesis table 5.3')
mk('zero_rest_length', 'inner_rest = 0.45', 'inner_rest = 0.0')
mk('syntax_error', 'pairs = [[0, 1], [2, 3], [4, 5], [6, 7], [8, 9], [10, 11]]', 'pairs = [[0, 1], [2, 3], [4, 5], [6, 7], [8, 9], [10, 11]')
mk('missing_key', 'k = 1000.0                  # N/m, thesis table 5.3\n', '')
mk('wrong_type', 'substeps = 4', 'substeps = "four"')
mk('too_few_substeps', 'substeps = 4', 'substeps = 1')
mk('strut_length', '[ 0.1946,  0.5,     0.0   ],  # 3  strut B', '[ 0.1946,  0.7,     0.0   ],  # 3  strut B')
mk('bad_variant', 'inertia = "thesis"          # thesis | solid_rod', 'inertia = "hollow"          # thesis | solid_rod')
mk('too_few_nodes', '    [ 0.5,     0.0,    -0.1946],  # 11 strut F\n', '')
mk('anchor_outside', 'anchor_radius = 0.0         # m', 'anchor_radius = 0.2         # m')
mk('duplicate_string', '[6, 10], [6, 11], [7, 8], [7, 9],', '[6, 10], [6, 11], [7, 8], [8, 7],')
