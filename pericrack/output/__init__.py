"""Tables, figures, VTK for ParaView, 3-D pictures."""
