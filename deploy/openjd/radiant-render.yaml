# An Open Job Description job template: a frame rendered as Tiles tasks by `radiant render
# --tile`, then merged by `radiant merge`, with `radiant` on PATH. Run it on this machine:
#
#   openjd run deploy/openjd/radiant-render.yaml --step Merge --run-dependencies \
#     -p Scene=$PWD/assets/scenes/cornell.toml -p OutDir=$PWD/out -p Tiles=4 \
#     -p "RenderOptions=--shading path --spp 64 --width 256 --height 256 --backend cpu"
#
# and submit it unchanged to an OpenJD farm (AWS Deadline Cloud: `deadline bundle submit`
# with this file as the bundle's template.yaml). Scene and OutDir must be on storage every
# worker sees. Frames instead of tiles: deploy/openjd/radiant-frames.yaml.
specificationVersion: jobtemplate-2023-09
name: radiant render {{Param.Tiles}} tiles
parameterDefinitions:
  - name: Scene
    type: PATH
    objectType: FILE
    dataFlow: IN
    description: The scene file (.toml) or glTF model.
  - name: OutDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
    description: Where the tiles (tile-K.exr) and the merged image go.
  - name: Tiles
    type: INT
    default: 4
    minValue: 1
    maxValue: 4096
    description: How many tiles (bands of rows) to split the frame into, one task each.
  - name: RenderOptions
    type: STRING
    default: "--shading path --spp 64 --backend cpu"
    description: Options for `radiant render` (size, pass, samples, seed …), the same for every tile.
  - name: Output
    type: STRING
    default: frame.exr
    description: The merged image's file name in OutDir (.exr or .png).
steps:
  - name: Render
    parameterSpace:
      taskParameterDefinitions:
        - name: Tile
          type: INT
          range: "1-{{Param.Tiles}}"
    script:
      actions:
        onRun:
          command: bash
          args: ["{{Task.File.Run}}"]
      embeddedFiles:
        - name: Run
          type: TEXT
          data: |
            set -euo pipefail
            k=$(( {{Task.Param.Tile}} - 1 ))
            mkdir -p "{{Param.OutDir}}"
            radiant render "{{Param.Scene}}" {{Param.RenderOptions}} \
              --tile "$k/{{Param.Tiles}}" -o "{{Param.OutDir}}/tile-$k.exr"
  - name: Merge
    dependencies:
      - dependsOn: Render
    script:
      actions:
        onRun:
          command: bash
          args: ["{{Task.File.Run}}"]
      embeddedFiles:
        - name: Run
          type: TEXT
          data: |
            set -euo pipefail
            radiant merge "{{Param.OutDir}}"/tile-*.exr -o "{{Param.OutDir}}/{{Param.Output}}"
