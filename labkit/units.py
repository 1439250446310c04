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
#: The rig software multiplies the position error (output counts) by 2K: the 2 is fixed.
RIG_GAIN_FACTOR = 2.0
#: PWM units of the step tests' positive drive segment.
STEP_DRIVE_PWM = 127
#: Volts the report assigns to the +127 drive: it divides the final speed by 24 V (full scale).
REPORT_DRIVE_VOLTS = 24.0
#: Volts the +127 drive really is at the amplifier: 127·24/128 = 23.8125 V (0.79 % below 24 V).
STEP_DRIVE_VOLTS = STEP_DRIVE_PWM * VOLTS_PER_PWM
#: Decimals the difference-equation coefficients a1, a2, c0, c1 are typed into the rig with.
TYPED_COEFFICIENT_DECIMALS = 5
#: Decimals the position gain K is typed into the rig with.
TYPED_GAIN_DECIMALS = 2
