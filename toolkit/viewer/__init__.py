"""The interactive viewer (moderngl-window + imgui)."""
