from setuptools import find_packages, setup

package_name = 'amslam_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='amslam developers',
    maintainer_email='amslam-dev@users.noreply.github.com',
    description='The orchestrator: starts the node graph as processes, waits for readiness, drives episodes and evaluations.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'foxglove_bridge = amslam_bringup.foxglove_bridge:main',
        ],
    },
)
