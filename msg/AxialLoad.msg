# An axial load on a helix (inverse problem B): the force and moments that define it, independent of R.
# The node solves it like a wrench (~axial_load); the helix axis is +z of header.frame_id (the base frame).
Header header
float64 axial_force    # F signed along the axis [N]
float64 axial_moment   # M_par = m . k [N m]
float64 twist_moment   # M3 = m . t [N m]
