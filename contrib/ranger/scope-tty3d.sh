#!/usr/bin/env bash
# ranger: 3D models drawn by tty3d in the preview column.
# Put these lines (or `source` this file) near the top of handle_extension() in
# ~/.config/ranger/scope.sh (`ranger --copy-config=scope` makes one), where FILE_PATH,
# FILE_EXTENSION_LOWER, PV_WIDTH and PV_HEIGHT are set; exit status 0 makes ranger
# redraw the preview when the column's size changes. (ranger shows no previews to root.)
case "${FILE_EXTENSION_LOWER}" in
    obj | stl | ply | gltf | glb)
        tty3d "${FILE_PATH}" --frame --size "${PV_WIDTH}x${PV_HEIGHT}" --color 256 && exit 0
        exit 1 ;;
esac
