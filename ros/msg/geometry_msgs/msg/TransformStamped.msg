Header header
string child_frame_id # the frame id of the child frame
Transform transform
