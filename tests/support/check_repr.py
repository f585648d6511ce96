# SPDX-License-Identifier: GPL-3.0-or-later
"""Oracle for reb_format_double: each line of the file argv[1] is "<16 hex digits of the double's
bits> <rebsim's text>". Python's repr(float) is the shortest round-trip decimal, nearest among the
shortest (David Gay's mode 0): the digits and exponent of both must be equal (the layout may differ:
repr switches to scientific at 1e16, rebsim takes the shorter one). Exit 0 or 1 (the first
mismatches printed)."""
import decimal
import struct
import sys


def key(text):
    d = decimal.Decimal(text).normalize()
    return d.as_tuple()


def main():
    bad = n = 0
    with open(sys.argv[1]) as f:
        for line in f:
            h, mine = line.split()
            x = struct.unpack(">d", bytes.fromhex(h))[0]
            if x != x or x in (float("inf"), float("-inf")):
                continue
            n += 1
            if key(repr(x)) != key(mine) or float(mine) != x:
                bad += 1
                if bad <= 10:
                    print("mismatch: bits %s repr %s rebsim %s" % (h, repr(x), mine))
    print("check_repr: %d values compared with repr(), %d mismatches" % (n, bad))
    sys.exit(1 if bad or n == 0 else 0)


main()
