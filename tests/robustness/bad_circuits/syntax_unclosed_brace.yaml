# expect: YAML syntax error
# at: 5
components:
  tank: {type: tank
  vol: {type: volume, volume: 1 L}
