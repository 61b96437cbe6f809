from setuptools import find_packages, setup

package_name = 'amslam_mapping'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['neural_predictor/checkpoints/*.pt',
                                 'neural_predictor/checkpoints/*.json',
                                 'segmenter/checkpoints/*.pt', 'segmenter/checkpoints/*.json']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='amslam developers',
    maintainer_email='amslam-dev@users.noreply.github.com',
    description='Neural SLAM: local map prediction, spatial-transformer aggregation, explored area, small-object observations, and mapping_node.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'mapping_node = amslam_mapping.mapping_node:main',
        ],
    },
)
