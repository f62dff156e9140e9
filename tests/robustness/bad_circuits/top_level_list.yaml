# expect: top level must be a mapping
- tank
- pump
