int32[320] currents_mA
bool direct
