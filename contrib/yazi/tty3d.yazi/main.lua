-- yazi previewer plugin: 3D models drawn by tty3d in the preview pane.
-- Copy this folder to ~/.config/yazi/plugins/tty3d.yazi, then in ~/.config/yazi/yazi.toml:
--   [plugin]
--   prepend_previewers = [
--     { name = "*.{obj,stl,ply,gltf,glb,OBJ,STL,PLY,GLTF,GLB}", run = "tty3d" },
--   ]
-- (The plugin API of yazi 0.4 and later: `job` with `file` and `area`.)
local M = {}

function M:peek(job)
	local output = Command("tty3d")
		:arg({
			tostring(job.file.url),
			"--frame",
			"--size",
			string.format("%dx%d", job.area.w, job.area.h),
		})
		:stdout(Command.PIPED)
		:stderr(Command.PIPED)
		:output()
	if output and output.status.success then
		ya.preview_widgets(job, { ui.Text.parse(output.stdout):area(job.area) })
	else
		local err = output and output.stderr or "tty3d did not run"
		ya.preview_widgets(job, { ui.Text(err):area(job.area):wrap(ui.Text.WRAP) })
	end
end

function M:seek() end

return M
