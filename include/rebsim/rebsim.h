/* rebsim: hybrid model of rolling-element bearing vibration (Jablonski, Energies 2022, 15, 4819).
 * Umbrella header: includes every public module header.
 *
 * Copyright (C) 2026 the rebsim authors.
 * This program is free software: you can redistribute it and/or modify it under the terms of the
 * GNU General Public License as published by the Free Software Foundation, either version 3 of the
 * License, or (at your option) any later version. SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_REBSIM_H
#define REBSIM_REBSIM_H

#include "rebsim/core.h"
#include "rebsim/error.h"
#include "rebsim/speed.h"
#include "rebsim/impacts.h"
#include "rebsim/synth.h"
#include "rebsim/genjob.h"
#include "rebsim/pulse.h"
#include "rebsim/bearing.h"
#include "rebsim/io.h"
#include "rebsim/results.h"
#include "rebsim/spectrum.h"
#include "rebsim/envelope.h"
#include "rebsim/marker.h"
#include "rebsim/order.h"
#include "rebsim/analysis.h"
#include "rebsim/stft.h"
#include "rebsim/tacholess.h"
#include "rebsim/maps.h"
#include "rebsim/plot.h"
#include "rebsim/dataset.h"

#endif
