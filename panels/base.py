"""What every Emotional Avatar panel shares: it lives in View3D > Sidebar > Avatar."""


class SidebarPanel:
    """Mixin for ``bpy.types.Panel`` subclasses of this extension."""

    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Avatar"
