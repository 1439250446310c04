"""The rig's fixed scales: encoder counts, PWM units and volts (one place for each)."""

import math

#: Encoder counts per revolution (motor and output shaft).
COUNTS_PER_REV = 8192
#: Radians per encoder count.
RAD_PER_COUNT = 2.0 * math.pi / COUNTS_PER_REV
#: PWM units per volt at the amplifier (±128 units = ±24 V).
PWM_PER_VOLT = 128.0 / 24.0
#: Volts per PWM unit (24/128, exact in floating point).
VOLTS_PER_PWM = 24.0 / 128.0
#: The rig software clips its output at ±126 PWM units.
PWM_LIMIT = 126
#: The clip level in volts (126·24/128 = 23.625 V).
VOLT_LIMIT = PWM_LIMIT * VOLTS_PER_PWM
