#!/usr/bin/env python3
"""The MD5 sums ROS's own message tool library (genmsg, what catkin generates code with)
computes for message types from .msg files: prints {type: md5} as JSON.

    md5.py SEARCH_DIR... -- TYPE...
with each SEARCH_DIR a folder holding <package>/msg/*.msg.
"""
import json
import os
import sys

import genmsg
import genmsg.msg_loader


def main():
    argv = sys.argv[1:]
    split = argv.index("--")
    dirs, types = argv[:split], argv[split + 1:]
    search = {}
    for d in dirs:
        for pkg in sorted(os.listdir(d)):
            msg = os.path.join(d, pkg, "msg")
            if os.path.isdir(msg):
                search.setdefault(pkg, []).append(msg)
    out = {}
    for t in types:
        ctx = genmsg.MsgContext.create_default()
        spec = genmsg.msg_loader.load_msg_by_type(ctx, t, search)
        genmsg.msg_loader.load_depends(ctx, spec, search)
        out[t] = genmsg.compute_md5(ctx, spec)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
