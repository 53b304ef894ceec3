"""Exports of a trajectory for other software: an MCAP file of ROS 2 messages (``mcap``),
built from the message definitions of ``ros2_msgs``, the URDF's joint tree (``urdftree``)
and the messages of one trajectory (``messages``).

Nothing here imports the optional ``mcap`` packages until a file is written, so the main
install stays lean (``pip install 'ptinto-opt[ros]'`` adds them).
"""
