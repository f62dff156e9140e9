# expect: 'components' must be a mapping
components:
  - tank
  - pump
