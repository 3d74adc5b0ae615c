# Bad-input fixture: a YAML syntax error (the flow list on line 6 is never closed).
name: bad_yaml_syntax
robot:
  urdf: ../../../robots/uemura_2link.urdf
  tip_frame: tip
  gravity: [0, -9.81, 0
impact: {restitution: 0.5}
