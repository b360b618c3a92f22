#!/usr/bin/env python3
"""python-canopen's reading of an EDS, as JSON on stdout (for interop_eds_test.cpp).

    od_dump.py SOURCE_DIR EDS NODE_ID

Every object as canopen.import_od parsed it (index, sub-index, name, DataType, AccessType,
readable/writable as canopen judges them, PDOMapping, limits, the default with $NODEID
resolved), [DeviceInfo]'s numbers, and every warning canopen logged while parsing.
Exit status 77 (skip) when python-canopen or python-can is missing.
"""

import json
import logging
import sys

import interop_env


class Collect(logging.Handler):
    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages = []

    def emit(self, record):
        self.messages.append(record.getMessage())


def variable(v):
    default = v.default
    if isinstance(default, (bytes, bytearray)):
        default = default.hex()
    return {
        "index": v.index,
        "subindex": v.subindex,
        "name": v.name,
        "data_type": v.data_type,
        "access": v.access_type,
        "readable": v.readable,
        "writable": v.writable,
        "pdo_mappable": v.pdo_mappable,
        "min": v.min,
        "max": v.max,
        "default": default,
        "relative": v.relative,
    }


def main():
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    source_dir, eds, node = sys.argv[1], sys.argv[2], int(sys.argv[3], 0)
    canopen = interop_env.import_canopen(source_dir)
    collect = Collect()
    logging.getLogger("canopen").addHandler(collect)
    od = canopen.import_od(eds, node)
    objects = []
    for index in sorted(od.indices):
        obj = od[index]
        if isinstance(obj, canopen.objectdictionary.ODVariable):
            objects.append(variable(obj))
        else:
            objects.extend(variable(obj[s]) for s in sorted(obj.subindices))
    info = od.device_information
    print(json.dumps({
        "vendor_number": info.vendor_number,
        "product_number": info.product_number,
        "revision_number": info.revision_number,
        "nr_of_rxpdo": info.nr_of_RXPDO,
        "nr_of_txpdo": info.nr_of_TXPDO,
        "objects": objects,
        "warnings": collect.messages,
    }, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
