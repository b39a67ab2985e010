"""The grinding task's pieces (workpiece, tool, material, collision), framework-independent."""
