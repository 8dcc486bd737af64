"""Software-in-the-loop: the generated controller library against the stand-in wing,
with the DAQ (3 kHz, mean per step, raw counts) and PWM (560 Hz edges, ns quantisation)."""
