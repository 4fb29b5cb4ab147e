Header      header
float64[]   currents
