components:
  tank: {type: tank}
  # Druck über
